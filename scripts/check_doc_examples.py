"""Checks that every fenced code block of a docs page appears, line for line, in one of the
files CI runs (examples/, tests/, scripts/, python/), so the page cannot drift from them.
Usage: python3 scripts/check_doc_examples.py docs/embedding.md"""

import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parent.parent
page = pathlib.Path(sys.argv[1])
text = page.read_text()
blocks = re.findall(r"^```([a-z+#]*)\n(.*?)^```", text, flags=re.S | re.M)
sources = []
for folder in ("examples", "tests", "scripts", "python"):
    for f in (root / folder).rglob("*"):
        if f.is_file() and f.suffix in (".cpp", ".c", ".h", ".hpp", ".cs", ".py", ".sh", ".txt"):
            sources.append((f, [l.strip() for l in f.read_text(errors="replace").splitlines()]))


def found(block):
    lines = [l.strip() for l in block.strip().splitlines() if l.strip()]
    for f, src in sources:
        body = [l for l in src if l]
        for i in range(len(body) - len(lines) + 1):
            if body[i:i + len(lines)] == lines:
                return f
    return None


missing = 0
for lang, block in blocks:
    if lang in ("sh", "console", "text", ""):
        continue  # commands and output, not code
    where = found(block)
    if where is None:
        print(f"{page}: a {lang} block is in no file CI runs:\n{block}", file=sys.stderr)
        missing += 1
checked = sum(1 for lang, _ in blocks if lang not in ("sh", "console", "text", ""))
if missing:
    sys.exit(1)
print(f"{page}: all {checked} code blocks are in files CI runs")
