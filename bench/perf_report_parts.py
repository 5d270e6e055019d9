#!/usr/bin/env python3
"""Where a `zbar study --json --report` run's perf samples go, by part (README "The report from
the result itself"): each part's share of all samples with its callees (`perf report --children`),
taken as the largest share of any symbol matching its pattern; the kernel's is the sum of its
own samples. Parts overlap (the figures hold the scatter points and the PNG encoding).

    perf record -F 250 --call-graph dwarf,16384 -o p.data build/cli/zbar-full study --samples 1000 --grid 100x100 --json s.json --report r --no-pdf
    /usr/bin/python3 bench/perf_report_parts.py p.data
"""
import re, subprocess, sys

PARTS = [
    ("engine's tasks (SampledRun::run_chunk)", r"SampledRun::run_chunk\b"),
    ("JSON text (write_json_text)", r"zbar::tolerance::write_json_text\b"),
    ("  of which nlohmann's grisu2", r"dtoa_impl::grisu2<double>"),
    ("summaries' tree built (tolerance::to_json)", r"zbar::tolerance::to_json\b"),
    ("summaries' tree read (read_pose)", r"zbar::reports::study::read_pose\b"),
    ("summaries' tree freed (json_value::destroy)", r"json_value::destroy"),
    ("summaries from the result (summary_pose)", r"zbar::reports::study::summary_pose\b"),
    ("figures and page (write_page)", r"zbar::reports::write_page\b"),
    ("  scatter points (c_plpoin)", r"\bc_plpoin\b"),
    ("  PNG encoding (encode_png)", r"encode_png\b"),
]

for f in sys.argv[1:]:
    out = subprocess.run(["perf", "report", "-i", f, "--children", "--sort", "symbol", "--stdio", "-g", "none"],
                         capture_output=True, text=True).stdout
    best, kernel = {}, 0.0
    for line in out.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+([\d.]+)%\s+(\[.\])\s+(.*)", line)
        if not m:
            continue
        children, own, kind, name = float(m.group(1)), float(m.group(2)), m.group(3), m.group(4)
        if kind == "[k]":
            kernel += own
        for part, pattern in PARTS:
            if re.search(pattern, name):
                best[part] = max(best.get(part, 0.0), children)
    print("==", f)
    for part, _ in PARTS:
        print(f"{part}: {best.get(part, 0.0):.1f}%")
    print(f"kernel (own samples): {kernel:.1f}%")
