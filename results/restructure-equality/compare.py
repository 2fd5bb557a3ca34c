"""Compare the progress.csv files of two run.sh output folders, every column but wall_s."""
import csv
import pathlib
import sys

a, b = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
ok = True
for pa in sorted(a.rglob("progress.csv")):
    pb = b / pa.relative_to(a)
    if not pb.exists():
        print("MISSING", pb)
        ok = False
        continue
    with pa.open() as fa, pb.open() as fb:
        ra, rb = list(csv.DictReader(fa)), list(csv.DictReader(fb))
    diffs = [(x["episode"], k, x[k], y[k]) for x, y in zip(ra, rb) for k in x
             if k != "wall_s" and x[k] != y[k]]
    same = len(ra) == len(rb) and not diffs
    print(("SAME " if same else "DIFF ") + str(pa.relative_to(a)), len(ra), len(rb), diffs[:3])
    ok &= same
print("ALL SAME" if ok else "DIFFERENCES")
