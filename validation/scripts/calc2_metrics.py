#!/usr/bin/env python3
"""Lead measures of a calc-2 run (no numpy needed).

usage: calc2_metrics.py OUTDIR [label]
Reads OUTDIR/particles_t0000259200s.csv (3 days), OUTDIR/summary.json and OUTDIR/leads.csv and
prints one row: failed fraction, max u_n/u0 and where, max |u_t|/u0 and where, the share of the
total sum|u_n| and sum|u_t| carried by the top 5% of the points (1.0 = all in 5% of the points,
0.05 = uniform), open-water fraction, free-edge displacement (max x - 25 km), mean and max |v|,
the number of 'noisy' points (|v| > 10 x median |v|), smallest CFL dt (dt_min on older
summaries, which counts the snapshot-landing steps), steps, wall, and the mean speed of the
lower-left corner (x < 5 km, y < 10 km) over the mean speed of all the ice.
"""
import csv, json, math, sys, glob, os

U0 = 100.0
d = sys.argv[1]
label = sys.argv[2] if len(sys.argv) > 2 else os.path.basename(d.rstrip('/'))
snaps = sorted(glob.glob(os.path.join(d, 'particles_t*s.csv')))
f = snaps[-1]
rows = list(csv.DictReader(open(f)))
n = len(rows)
un_p, ut_p = [], []
best_un = (0, 0, 0)
best_ut = (0, 0, 0)
failed = 0
speeds = []
xmax = -1e30
ll = []
for r in rows:
    x, y = float(r['x']), float(r['y'])
    xmax = max(xmax, x)
    speeds.append(math.hypot(float(r['vx']), float(r['vy'])))
    if x < 5000.0 and y < 10000.0:
        ll.append(speeds[-1])
    nc = int(r['n_cracks'])
    if nc > 0:
        failed += 1
    su, st = 0.0, 0.0
    for k in range(1, nc + 1):
        un = float(r['crack%d_un' % k]); ut = abs(float(r['crack%d_ut' % k]))
        su += un; st += ut
        if un > best_un[0]:
            best_un = (un, x, y)
        if ut > best_ut[0]:
            best_ut = (ut, x, y)
    un_p.append(su); ut_p.append(st)

def top_share(v, frac=0.05):
    s = sum(v)
    if s <= 0:
        return 0.0
    k = max(1, int(round(frac * len(v))))
    return sum(sorted(v, reverse=True)[:k]) / s

sp = sorted(speeds)
med = sp[len(sp) // 2]
noisy = sum(1 for s in speeds if s > 10 * med)
summ = json.load(open(os.path.join(d, 'summary.json')))
lr = list(csv.DictReader(open(os.path.join(d, 'leads.csv'))))[-1]
ratio_ll = (sum(ll) / len(ll)) / (sum(speeds) / n) if ll else float('nan')
print('| %s | %d | %.0f%% | %.2f (%.1f, %.1f) | %.2f (%.1f, %.1f) | %.2f | %.2f | %.3f | %.2f | %.4f | %.3f | %d | %.2f | %d | %.1f | %.2f |' % (
    label, n, 100.0 * failed / n,
    best_un[0] / U0, best_un[1] / 1e3, best_un[2] / 1e3,
    best_ut[0] / U0, best_ut[1] / 1e3, best_ut[2] / 1e3,
    top_share(un_p), top_share(ut_p), float(lr['open_water_fraction']),
    (xmax - 25000.0) / 1e3, sum(speeds) / n, sp[-1], noisy,
    summ.get('dt_cfl_min', summ['dt_min']), summ['steps'], summ['wall_seconds'], ratio_ll))
