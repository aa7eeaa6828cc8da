#!/usr/bin/env python3
"""Flags exits from the simulator's AVX2 functions that may leave the upper halves of the YMM
registers dirty: a call, tail jump or return after 256-bit work with no vzeroupper in between.
Dirty upper halves made the SSE code after them run 4x slower on the machine measured (see
docs/performance.md, "Simulator"), and GCC 12 once left one out.

    scripts/check-vzeroupper.py [BINARY]     (default build/bin/sim_bench)

It reads `objdump -d` in address order, not along the control flow, so it can miss a dirty path
or flag a clean one; it is a check to run after changing those functions, not a proof.
Exits 1 when it flags anything."""
import re
import subprocess
import sys

binary = sys.argv[1] if len(sys.argv) > 1 else "build/bin/sim_bench"
text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-C", binary],
                      check=True, capture_output=True, text=True).stdout
flagged = 0
name, dirty = None, False
for line in text.splitlines():
    head = re.match(r"^[0-9a-f]+ <(.*)>:$", line)
    if head:
        found = re.search(r"::(\w+_avx2)\(", head.group(1))
        name, dirty = (found.group(1) if found else None), False
        continue
    if name is None or "\t" not in line:
        continue
    insn = line.split("\t", 1)[1]
    if "vzeroupper" in insn:
        dirty = False
        continue
    if "%ymm" in insn or "%zmm" in insn:
        dirty = True
    out = re.search(r"\b(call|jmp)\s+[0-9a-f]+ <([^>]*)>", insn)
    leaves = re.match(r"\s*ret", insn) or (out and name not in out.group(2))
    if leaves and dirty:
        flagged += 1
        print(f"{name}: {line.split(':')[0].strip()}: {insn.strip()[:80]}")
print(f"{flagged} exit(s) after 256-bit work without vzeroupper")
sys.exit(1 if flagged else 0)
