"""Walk the data flow once for the seed scenario: parameters -> plants -> release -> comparison.

Run: python designs/seed_release.py  (the same code as `hasctl reproduce-seed`).
"""

from hasctl.parameters import thesis
from hasctl.seed import format_report, reproduce_seed

if __name__ == "__main__":
    print(format_report(reproduce_seed(thesis())))
