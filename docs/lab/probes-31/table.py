"""Median evaluations to a target per task x optimizer x options (inf counted as unsolved)."""
import sqlite3, sys, json, math, statistics
from collections import defaultdict
db, target = sys.argv[1], float(sys.argv[2])
c = sqlite3.connect(f"file:{db}/results.sqlite?mode=ro", uri=True)
rows = c.execute("select r.task, r.optimizer, r.options, r.seed, r.instance, r.status, r.episodes, h.episodes from runs r left join target_hits h on h.run_id = r.id and abs(h.target - ?) < 1e-15 * ?", (target, target)).fetchall()
d = defaultdict(list)
for task, opt, o, seed, inst, st, ep, hit in rows:
    if st != "finished": continue
    o = json.loads(o); tr = o.pop("reward_transform", "auto" if opt.startswith("more-") else "")
    d[(task, opt, tr)].append(hit if hit is not None else math.inf)
for k in sorted(d):
    v = d[k]; med = statistics.median(v)
    print(",".join(map(str, k)), len(v), med, sorted(v), sep=",")
