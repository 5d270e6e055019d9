#!/usr/bin/env python3
"""The share of perf samples by part of a zbar study, averaged over several perf.data files.

    for i in 1 2 3 4 5; do perf record -F 10000 -o p$i.data build/cli/zbar study --samples 100000 --grid 3x3 --json o.json; done
    /usr/bin/python3 bench/perf_parts.py p1.data p2.data p3.data p4.data p5.data

Each symbol of `perf report --no-children --sort symbol` goes to the first part whose pattern
it matches (kernel symbols to the kernel), the rest to "the rest".
"""
import re,collections,subprocess,sys
# Parts in order; a symbol counts for the first that matches.
parts=[('sampling (Philox, normal quantiles, deviations)',r'PhiloxUnits|fill16|NormalQuantiles|deviations|standard_normal'),
 ('geometry preparation (draw_batch, PrepareBatch)',r'draw_batch|PrepareBatch|prepare_batch'),
 ('posing (EvaluateBatch, atan2 fallback)',r'EvaluateBatch|evaluate_batch|atan2'),
 ('power sums (AccumulateLanes, reduce_into)',r'AccumulateLanes|accumulate_lanes|reduce_into'),
 ('regression cross moments',r'AccumulateRegression|accumulate_regression'),
 ('per-lane bookkeeping (run_chunk)',r'run_chunk'),
 ('finishing poses (quantiles, contributions, DLM)',r'finish_pose|regression_contributions|value_at|quantile_from|fill_dlm|sensitivities|pose_nominal|Jet|execute|merge'),
 ('JSON text (number formatting, layout)',r'grisu2|to_chars|JsonText|write_json|format_buffer|rounded|basic_string|append'),
 ('libhwy start-up (TimerResolution)',r'TimerResolution'),
 ('kernel (exec, page faults)',r'^\[k\]'),
 ('dynamic loader',r'_dl_|do_lookup|dl_|init_cpu_features|handle_amd')]
tot=collections.Counter(); n=0
for f in sys.argv[1:]:
    out=subprocess.run(['perf','report','-i',f,'--no-children','--sort','symbol','--stdio'],capture_output=True,text=True).stdout
    n+=1
    for line in out.splitlines():
        m=re.match(r'\s*([\d.]+)%\s+(\[.\])\s+(.*)',line)
        if not m: continue
        pct=float(m.group(1)); name=m.group(2)+' '+m.group(3)
        for p,rx in parts:
            if re.search(rx,name if p.startswith('kernel') else m.group(3)) or (p.startswith('kernel') and m.group(2)=='[k]'):
                tot[p]+=pct; break
        else: tot['the rest']+=pct
for p,_ in parts+[('the rest',0)]: print(f'{p}: {tot[p]/n:.1f}%')
