"""The bond kernel's slot loop in a `cuobjdump -sass` listing (the backward branch whose body holds
the square roots' MUFU.RSQ, the first such): its instructions, convergence barriers, moves, branches."""
import collections
import re
import sys

ins = [(int(m.group(1), 16), m.group(2).strip()) for m in
       (re.match(r"\s*/\*([0-9a-f]{4,})\*/\s+(.*?);", line) for line in open(sys.argv[1])) if m]
for a, t in ins:
    target = re.search(r"BRA.*0x([0-9a-f]+)", t)
    if target and int(target.group(1), 16) < a:
        body = [re.sub(r"^@!?U?P\w+\s+", "", s).split()[0] for x, s in ins if int(target.group(1), 16) <= x <= a]
        if "MUFU.RSQ" in body:
            c = collections.Counter(body)
            print(f"{sys.argv[1]}: loop of {len(body)} instructions, BSSY+BSYNC {c['BSSY'] + c['BSYNC']}, "
                  f"moves {c['MOV'] + c['IMAD.MOV.U32']}, branches {c['BRA']}, selects {c['FSEL']}")
            break
