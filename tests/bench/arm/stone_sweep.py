#!/usr/bin/env python3
"""Wide stone sweep over the `iwm_arm simulate` command line: the guard's peak-force bound.

Usage: stone_sweep.py IWM_ARM [--config FILE]
588 runs: F_r 3/5/10/20 N x soils 200-20,000 N/m (7) x stones 0.25-25 mm deep (7) x surface
error -2/0/+2 cm, a random seed per case (fixed generator seed 7). Prints every case whose peak
force (max of measured and true) exceeds 1.2 F_r or whose true peak exceeds the 25 N limit, then
the count and the worst peak / F_r per set force.
"""
import json, subprocess, sys, itertools, random
from concurrent.futures import ThreadPoolExecutor
exe=sys.argv[1]; cfg=sys.argv[2:] 
def run(c):
    k,d,e,s,F=c
    out=subprocess.run([exe]+cfg+["simulate","--stiffness",str(k),"--stone-depth",str(d),"--surface-error",str(e),"--seed",str(s),"--force",str(F),"--hold","0.5","--json"],capture_output=True,text=True,check=True)
    j=json.loads(out.stdout); return c,j
random.seed(7)
cases=[]
for F in (3,5,10,20):
    for k in (200,400,1000,2500,5000,10000,20000):
        for d in (0.00025,0.0007,0.0015,0.003,0.006,0.012,0.025):
            for e in (-0.02,0.0,0.02):
                cases.append((k,d,e,random.randint(1,50),F))
bad=0; worst={}
with ThreadPoolExecutor(2) as p:
    for c,j in p.map(run,cases):
        pk=max(j['peak_force_n'],j['true_peak_force_n'])/c[4]
        worst[c[4]]=max(worst.get(c[4],0),pk)
        if pk>1.2 or j['true_peak_force_n']>25: bad+=1; print("BAD",c,j['status'],round(pk,3))
print(len(cases),"cases, >1.2 F_r:",bad,"worst peak/F_r by F_r:",{k:round(v,3) for k,v in worst.items()})
