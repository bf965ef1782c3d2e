#!/usr/bin/env python3
"""The code's shape limits (docs/architecture.md, "Code shape"): no file in
src/ over 600 lines, no function in src/ or include/ over 80 lines, unless
docs/architecture.md names it in its list of long functions with a reason.

Functions are found from the brace structure once comments, strings and
preprocessor lines are blanked: a '{' whose head (the text since the last
';', '{' or '}') ends a parameter list and is not a type, namespace or
control statement opens a function, unless it is inside one (lambdas count
as their function's lines). The script checks itself on a generated source
first, so a finder that stopped finding would fail rather than pass.

usage: test_code_shape.py SOURCE_DIR
"""
import os
import re
import sys
import tempfile

FILE_LIMIT = 600
FUNCTION_LIMIT = 80
NOT_A_FUNCTION = re.compile(r"^\s*(namespace|struct|class|union|enum|extern|template\s*<.*>\s*(struct|class))\b", re.S)
CONTROL = re.compile(r"^\s*(if|for|while|switch|do|else|return|catch|try)\b")


def blank(src):
    """The source with comments, string and character literals and
    preprocessor lines blanked, newlines kept (line numbers stay right)."""
    out, i, n = [], 0, len(src)
    while i < n:
        if src.startswith("//", i):
            j = src.find("\n", i)
            i = n if j < 0 else j
            continue
        if src.startswith("/*", i):
            j = src.find("*/", i + 2)
            out.append("\n" * src[i:j + 2].count("\n"))
            i = j + 2
            continue
        m = re.match(r'R"([^(\s]*)\(', src[i:i + 40]) if src.startswith('R"', i) else None
        if m:
            end = ")" + m.group(1) + '"'
            j = src.find(end, i) + len(end)
            out.append('""' + "\n" * src[i:j].count("\n"))
            i = j
            continue
        c = src[i]
        if c == '"' or (c == "'" and not (i > 0 and src[i - 1].isalnum())):
            j = i + 1
            while j < n and src[j] != c:
                j += 2 if src[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
            continue
        out.append(c)
        i += 1
    return re.sub(r"(?m)^[ \t]*#.*$", "", "".join(out))


def functions(path):
    """(lines, first line, name) of every function defined in the file."""
    s = blank(open(path, encoding="utf-8").read())
    found, stack, last, line = [], [], 0, 1
    for i, c in enumerate(s):
        if c == "\n":
            line += 1
        if c not in ";{}":
            continue
        head = s[last:i].strip()
        last = i + 1
        if c == "{":
            in_function = any(kind == "f" for kind, _, _ in stack)
            is_function = (not in_function and head.endswith((")", "const", "override", "noexcept", "final"))
                           and ")" in head and not NOT_A_FUNCTION.match(head) and not CONTROL.match(head)
                           and "=" not in head.split("(")[0])
            if is_function:
                words = head.split("(")[0].split()
                stack.append(("f", line, words[-1] if words else "?"))
            else:
                stack.append(("o", line, ""))
        elif c == "}" and stack:
            kind, first, name = stack.pop()
            if kind == "f":
                found.append((line - first + 1, first, name))
    return found


def self_check():
    body = "\n".join("  x += %d;" % k for k in range(90))
    src = ("namespace a {\nstruct S {\n  int f() const {\n    return 1;\n  }\n};\n"
           "// a comment with a brace {\nint long_one(int x) {\n  auto l = [&](int y) {\n    return y;\n  };\n"
           + body + '\n  const char* s = "}";\n  return l(x);\n}\n}  // namespace a\n')
    with tempfile.NamedTemporaryFile("w", suffix=".cpp", delete=False) as f:
        f.write(src)
    try:
        got = {name: n for n, _, name in functions(f.name)}
    finally:
        os.unlink(f.name)
    assert got.get("f") == 3, got
    assert got.get("long_one") == 97, got
    assert len(got) == 2, got


def allowed_long(doc):
    """The functions docs/architecture.md lists as long, with a reason."""
    text = open(doc, encoding="utf-8").read()
    m = re.search(r"Long functions[^\n]*\n(.*?)(\n\n|\Z)", text, re.S)
    return set(re.findall(r"^- `([A-Za-z_:]+)`", m.group(1), re.M)) if m else set()


def main():
    root = sys.argv[1]
    self_check()
    allowed = allowed_long(os.path.join(root, "docs", "architecture.md"))
    problems, seen = [], set()
    for top in ("src", "include"):
        for dirpath, _, files in os.walk(os.path.join(root, top)):
            for fn in sorted(files):
                if not fn.endswith((".cpp", ".hpp")):
                    continue
                path = os.path.join(dirpath, fn)
                rel = os.path.relpath(path, root)
                nlines = sum(1 for _ in open(path, encoding="utf-8"))
                if top == "src" and nlines > FILE_LIMIT:
                    problems.append("%s: %d lines (limit %d)" % (rel, nlines, FILE_LIMIT))
                for n, first, name in functions(path):
                    if n <= FUNCTION_LIMIT:
                        continue
                    if name in allowed:
                        seen.add(name)
                        continue
                    problems.append("%s:%d: %s is %d lines (limit %d; or list it under \"Long functions\" in "
                                    "docs/architecture.md with the reason)" % (rel, first, name, n, FUNCTION_LIMIT))
    for name in sorted(allowed - seen):
        problems.append("docs/architecture.md lists %s as a long function, but it is not over %d lines (or gone): "
                        "drop it from the list" % (name, FUNCTION_LIMIT))
    for p in problems:
        print("FAIL: " + p)
    if problems:
        sys.exit(1)
    print("ok: no file in src/ over %d lines, no function over %d lines but the %d listed" %
          (FILE_LIMIT, FUNCTION_LIMIT, len(seen)))


if __name__ == "__main__":
    main()
