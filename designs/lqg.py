"""The 'lqg' design against the passive car on ISO 8608 class C (60 km/h) and Alleyne's 5 cm bump.

Run: python designs/lqg.py [thesis|upgraded ...]
"""

from _common import report

if __name__ == "__main__":
    report("lqg")
