#!/usr/bin/python3
"""Every file path, scene key, command-line flag and subcommand that
README.md, REPRODUCTION.md, BENCHMARKS.md and docs/*.md name exists: paths
in the repository (relative to the root, or to the document for links),
scene keys in `foamjam fields`, flags in some `foamjam <command> --help`,
subcommands in `foamjam --help`. And no document, source, test, sweep or
script cites a file outside the repository (the physics contract the
project was built from is not shipped: docs/model.md is its public form).
The checker first runs on a planted text and must find each planted fault.

    test_doc_refs.py FOAMJAM ROOT

What counts as a reference (so prose stays free): a markdown link target,
or an inline code span that is one token. A path names a file or folder
under the root (src/, include/, tests/, bench/, sweeps/, plots/, scripts/,
docs/, .ci/) or a top-level file; outputs (out/, build/) and placeholders
(capitals, <...>, *, ...) are not checked. A scene key is a dotted token
starting with a scene section; a flag is a token starting with --.
"""
import os
import re
import subprocess
import sys

fj, root = sys.argv[1], sys.argv[2]
docs = ["README.md", "REPRODUCTION.md", "BENCHMARKS.md"] + sorted("docs/" + f for f in os.listdir(os.path.join(root, "docs")) if f.endswith(".md"))

fields = subprocess.run([fj, "fields"], capture_output=True, text=True, check=True).stdout
keys = set()
for line in fields.splitlines():
    m = re.match(r"\| (?:\*\*)?`([^`]+)`", line)
    if m:
        keys.add(m.group(1))
sections = {k.split(".")[0] for k in keys}

helps = subprocess.run([fj, "--help"], capture_output=True, text=True).stdout
commands = re.findall(r"^  (\w+)\s", helps, re.M)
flags = set(re.findall(r"(--[a-z][a-z0-9-]*)", helps))
for c in commands:
    flags |= set(re.findall(r"(--[a-z][a-z0-9-]*)", subprocess.run([fj, c, "--help"], capture_output=True, text=True).stdout))
# Flags of the project's scripts (scripts/*.sh, plots/*.sh, bench/*, plots/*.py) count too.
for d in ("scripts", "plots", "bench"):
    for f in os.listdir(os.path.join(root, d)):
        p = os.path.join(root, d, f)
        if os.path.isfile(p) and f.endswith((".sh", ".py", ".cpp")):
            flags |= set(re.findall(r"(--[a-z][a-z0-9-]*)", open(p, errors="replace").read()))

TOP = ("src/", "include/", "tests/", "bench/", "sweeps/", "plots/", "scripts/", "docs/", ".ci/")
n_path = n_key = n_flag = n_cmd = 0


def check(doc, text):
    """The faults of one document's text (doc: its path, for links)."""
    global n_path, n_key, n_flag, n_cmd
    bad = []
    text_nocode = re.sub(r"```.*?```", "", text, flags=re.S)
    spans = re.findall(r"`([^`\n]+)`", text_nocode)
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text_nocode)
    for target in links:
        if "://" in target:
            continue
        n_path += 1
        p = os.path.normpath(os.path.join(root, os.path.dirname(doc), target))
        if not os.path.exists(p):
            bad.append(f"{doc}: link {target} does not exist")
    for s in spans:
        tok = s.strip()
        if " " in tok or not tok:
            continue
        if tok.startswith("--"):
            f = re.match(r"--[a-z][a-z0-9-]*", tok)
            if f:
                n_flag += 1
                if f.group(0) not in flags:
                    bad.append(f"{doc}: flag {f.group(0)} is in no command's --help or script")
            continue
        if tok.startswith(TOP) or re.fullmatch(r"[A-Za-z_]+\.(md|txt|json)", tok) and os.path.exists(os.path.join(root, tok)):
            if re.search(r"[A-Z]{2,}|<|\*|\.\.\.|\{|\$|=", tok.replace("README", "").replace("BENCHMARKS", "").replace("REPRODUCTION", "").replace("CMakeLists", "")):
                continue
            path = tok.split(":")[0].rstrip(",.;")
            n_path += 1
            if not os.path.exists(os.path.join(root, path)):
                bad.append(f"{doc}: path {path} does not exist")
            continue
        m = re.fullmatch(r"([a-z_]+)\.([a-z_A-Z0-9.]+)", tok)
        if m and m.group(1) in sections and not re.search(r"\.(json|h5|csv|py|sh|cpp|hpp|md|png)$", tok):
            n_key += 1
            if tok not in keys and not any(k.startswith(tok + ".") for k in keys):
                bad.append(f"{doc}: scene key {tok} is not in foamjam fields")
    for s in spans:
        m = re.match(r"foamjam ([a-z_]+)", s.strip())
        if m:
            n_cmd += 1
            if m.group(1) not in commands:
                bad.append(f"{doc}: subcommand foamjam {m.group(1)} is not in foamjam --help")
    return bad


# The checker must find planted faults (so a broken finder cannot pass).
planted = check("docs/planted.md", "`docs/no_such_file.md` `--no-such-flag` `forces.no_such_key` `foamjam no_such_command` [x](no_such_link.md)")
assert len(planted) == 5, planted
n_path = n_key = n_flag = n_cmd = 0

bad = []
for doc in docs:
    bad += check(doc, open(os.path.join(root, doc)).read())

# Citations of files outside the repository: the contract's name, or a path
# that leaves the tree, in any tracked text file.
OUTSIDE = re.compile(r"\bMODEL\.md\b|\.\./shared|\bSTYLE\.md\b")
git = subprocess.run(["git", "-C", root, "ls-files"], capture_output=True, text=True)
if git.returncode == 0:
    tracked = git.stdout.split()
else:  # not a git checkout: every file but the build trees
    tracked = [os.path.relpath(os.path.join(d, f), root) for d, dirs, files in os.walk(root)
               for f in files if not os.path.relpath(d, root).startswith(("build", ".git", "out"))]
assert tracked, "no files to check for citations"
for f in tracked:
    if not f.endswith((".md", ".cpp", ".hpp", ".py", ".sh", ".json", ".txt")) or f == "tests/cli/test_doc_refs.py":
        continue
    for k, line in enumerate(open(os.path.join(root, f), errors="replace"), 1):
        if OUTSIDE.search(line):
            bad.append(f"{f}:{k}: cites a file outside the repository: {line.strip()[:100]}")

for b in bad:
    print("FAIL:", b)
print(f"{'ok' if not bad else 'FAIL'}: {n_path} paths, {n_key} scene keys, {n_flag} flags, {n_cmd} subcommands named in "
      f"{len(docs)} documents, citations outside the repository in {len(tracked)} files; {len(bad)} faults")
sys.exit(1 if bad else 0)
