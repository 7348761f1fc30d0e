"""Walk the data flow once for the seed scenario: parameters -> plants -> release -> comparison.

Run: python tools/seed_release.py   (a few seconds; the same code as `hasctl reproduce-seed`)
"""

from hasctl.model.parameters import thesis
from hasctl.studies.seed import format_report, reproduce_seed

if __name__ == "__main__":
    print(format_report(reproduce_seed(thesis())))
