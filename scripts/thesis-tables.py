#!/usr/bin/env python3
"""Extract the numeric rows of thesis Tables 4.2-4.39 and A.1-A.3 into docs/validation/thesis-tables.json.

Run once by hand when the reference text changes:
    python3 scripts/thesis-tables.py ../shared/reference/000_3078e29971207f4e.txt
The JSON is committed; `pontoon validate` reads it (include_str!), so neither CI nor the
validation run needs the thesis text. Each table: its caption and its rows, every cell a number
exactly as printed (signs kept: the thesis prints sagging and downward as negative).
"""
import json, re, sys

text = open(sys.argv[1], encoding="utf-8").read().splitlines()
out = {}
i = 0
while i < len(text):
    m = re.match(r"Table ((?:4\.\d+)|(?:A\.\d)): (.*)", text[i])
    if not m:
        i += 1
        continue
    tid, caption = m.group(1), m.group(2).strip()
    if tid in ("4.1",):
        i += 1
        continue
    j = i + 1
    rows, seen_table = [], False
    while j < len(text):
        line = text[j].strip()
        if line.startswith("|"):
            seen_table = True
            cells = [c.strip() for c in line.strip("|").split("|")]
            nums = []
            ok = True
            for c in cells:
                if c == "":
                    continue
                try:
                    nums.append(float(c.replace("$", "").replace("\\mathrm{e}", "e").replace(" ", "")))
                except ValueError:
                    ok = False
                    break
            if ok and nums:
                rows.append(nums)
        elif seen_table and line:
            break
        elif not seen_table and line.startswith("Table "):
            break
        j += 1
    # Captions broken over lines ("... 60 -tonne" / "two-axle ..."): keep the first line.
    caption = re.sub(r"\\mathrm\{~?([^}]*)\}", r"\1", caption)
    caption = re.sub(r"[$\\{}]", "", caption).replace("~", " ")
    caption = re.sub(r"\s+", " ", caption).replace(" -tonne", "-tonne")
    if rows:
        out[tid] = {"caption": caption, "rows": rows}
    i = j

json.dump(out, open("docs/validation/thesis-tables.json", "w"), indent=1)
print(len(out), "tables:", ", ".join(f"{k}({len(v['rows'])})" for k, v in out.items()))
