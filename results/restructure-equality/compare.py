"""Compare the progress.csv files of two run.sh output folders, every column but wall_s."""
import csv, sys, pathlib, math
a, b = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
ok = True
for pa in sorted(a.rglob('progress.csv')):
    pb = b / pa.relative_to(a)
    if not pb.exists(): print('MISSING', pb); ok = False; continue
    ra = list(csv.DictReader(pa.open())); rb = list(csv.DictReader(pb.open()))
    diffs = []
    for x, y in zip(ra, rb):
        for k in x:
            if k == 'wall_s': continue
            if x[k] != y[k]: diffs.append((x['episode'], k, x[k], y[k]))
    same = len(ra) == len(rb) and not diffs
    print(('SAME ' if same else 'DIFF ') + str(pa.relative_to(a)), len(ra), len(rb), diffs[:3])
    ok &= same
print('ALL SAME' if ok else 'DIFFERENCES')
