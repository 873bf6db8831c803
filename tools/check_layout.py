"""Checks the layout rules of the tree (README "Layout"); exits 1 with a list of what breaks them.

- no include/chibi/detail/ (each stage has its own detail/);
- nothing includes another folder's detail/ header (tests/<stage>/ may test its own stage's);
- no public header holds more than 150 lines of a detail namespace;
- no function in include/chibi/stylize.hpp is longer than 80 lines;
- one atomic writer, one union-find, one parallel-for in the tree.
Only the Python standard library is used.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
INC = ROOT / "include" / "chibi"
problems = []

if (INC / "detail").exists():
    problems.append("include/chibi/detail/ exists")

DETAIL_INC = re.compile(r'#\s*include\s*[<"]chibi/(\w+)/detail/')
for path in list(ROOT.glob("include/**/*.hpp")) + list(ROOT.glob("examples/**/*.[ch]pp")) + list(ROOT.glob("tests/**/*.[ch]pp")) + list(ROOT.glob("tools/**/*.cpp")):
    rel = path.relative_to(ROOT).as_posix()
    for m in DETAIL_INC.finditer(path.read_text(encoding="utf-8")):
        stage = m.group(1)
        if rel.startswith(f"include/chibi/{stage}/") or rel.startswith(f"tests/{stage}/"):
            continue
        problems.append(f"{rel} includes chibi/{stage}/detail/")

NS_DETAIL = re.compile(r'namespace\s+[\w:]*detail[\w:]*\s*\{')
for path in INC.rglob("*.hpp"):
    rel = path.relative_to(ROOT).as_posix()
    if "/detail/" in rel:
        continue
    lines, inside, depth = 0, False, 0
    for line in path.read_text(encoding="utf-8").splitlines():
        code = re.sub(r"//.*", "", line)
        if not inside and NS_DETAIL.search(code):
            inside, depth = True, 0
        if inside:
            lines += 1
            depth += code.count("{") - code.count("}")
            if depth <= 0:
                inside = False
    if lines > 150:
        problems.append(f"{rel}: {lines} lines of namespace detail (at most 150 in a public header)")

# function bodies in stylize.hpp: a line ending in '{' that opens a function, up to its closing brace
text = (INC / "stylize.hpp").read_text(encoding="utf-8").splitlines()
FUNC = re.compile(r'^\s*(?:[\w:<>,*&\s]+\s)?[\w~]+\s*\([^;]*\)\s*(?:const\s*)?(?::[^{]*)?\{\s*$')
i = 0
while i < len(text):
    if FUNC.match(text[i]) and not re.match(r'^\s*(if|for|while|switch|namespace|class|struct)\b', text[i]):
        depth, j = 0, i
        while j < len(text):
            depth += text[j].count("{") - text[j].count("}")
            if depth <= 0:
                break
            j += 1
        if j - i + 1 > 80:
            problems.append(f"include/chibi/stylize.hpp:{i + 1}: a function of {j - i + 1} lines (at most 80)")
        i = j
    i += 1

def count(pattern, where="include"):
    rx = re.compile(pattern)
    return [p.relative_to(ROOT).as_posix() for p in (ROOT / where).rglob("*.[ch]pp") if rx.search(p.read_text(encoding="utf-8"))]

for what, pattern in [("atomic writer (rename onto the target)", r"\brename\s*\("),
                      ("union-find (path halving)", r"parent_?\[[^\]]*\]\s*=\s*parent_?\["),
                      ("parallel-for (threads started)", r"emplace_back\(\s*worker\s*\)|std::thread\s+\w+\s*\(")]:
    found = sorted(set(count(pattern) + count(pattern, "examples")))
    allowed = {"atomic writer (rename onto the target)": {"include/chibi/io/file.hpp"},
               "union-find (path halving)": {"include/chibi/geometry/union_find.hpp"},
               "parallel-for (threads started)": {"include/chibi/geometry/parallel.hpp"}}[what]
    extra = [f for f in found if f not in allowed]
    if extra:
        problems.append(f"more than one {what}: " + ", ".join(sorted(set(found))))

if problems:
    print("check_layout.py: the tree breaks its layout rules:")
    for p in problems:
        print("  " + p)
    sys.exit(1)
print("check_layout.py: layout rules hold")
