#!/usr/bin/env python3
"""Every relative Markdown link in docs/ and the README points to a file that exists (pages that
other branches add are listed in docs/README.md as such and may be missing until merged)."""
import os
import re
import sys

docs, readme = sys.argv[1], sys.argv[2]
pending = set()
index = os.path.join(docs, "README.md")
for line in open(index):
    if "(added separately)" in line:
        pending.update(re.findall(r"\]\(([^)#]+)\)", line))
bad = 0
pages = [os.path.join(docs, f) for f in sorted(os.listdir(docs)) if f.endswith(".md")] + [readme]
for page in pages:
    for n, line in enumerate(open(page), 1):
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", line):
            if re.match(r"[a-z]+:", target):
                continue
            path = os.path.normpath(os.path.join(os.path.dirname(page), target))
            if not os.path.exists(path) and os.path.basename(target) not in pending:
                print(f"{page}:{n}: link to missing {target}")
                bad += 1
print("links:", "FAILED" if bad else "ok")
sys.exit(1 if bad else 0)
