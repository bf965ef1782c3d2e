#!/usr/bin/python3
"""REPRODUCTION.md's claims table against its data, and the pipeline that makes it.

    test_reproduce.py table ROOT            # every number of the table against docs/reproduction/
    test_reproduce.py quick FOAMJAM ROOT    # bash plots/reproduce.sh --quick, end to end

`table` runs plots/reproduction.py's check on the committed table and CSVs,
then plants faults in copies and requires the check to fail on each, naming
it: a wrong number in a cell, a changed value in a CSV, a CSV the table
names that is missing, a wrong CSV name in a row, a number typed into a
cell's text. `quick` runs the
reduced pipeline into a temporary directory and requires every sweep's
CSV, every figure the table names and a table whose numbers match its CSVs.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

PY = "/usr/bin/python3"


def run(*args, env=None):
    return subprocess.run(list(args), capture_output=True, text=True, env=env)


def fail(msg):
    sys.exit("test_reproduce: " + msg)


def table(root):
    tool = os.path.join(root, "plots", "reproduction.py")
    md, csvdir = os.path.join(root, "REPRODUCTION.md"), os.path.join(root, "docs", "reproduction")
    r = run(PY, tool, "check", csvdir, md)
    if r.returncode != 0:
        fail("the committed table disagrees with its CSVs:\n" + r.stdout + r.stderr)
    sys.path.insert(0, os.path.join(root, "plots"))
    import reproduction as rp
    text = open(md).read()
    lines = rp.table_of(text, md)
    if len(lines) != len(rp.ROWS) + 2:
        fail(f"the table has {len(lines) - 2} rows; plots/reproduction.py defines {len(rp.ROWS)} claims")
    with tempfile.TemporaryDirectory() as tmp:
        # 1. A wrong number in a held-drive cell: each row in turn.
        for k, line in enumerate(lines[2:]):
            cells = rp.split_row(line)
            held = cells[3]
            nums = list(rp.NUM.finditer(held))
            m = next((m for m in nums if "." in m.group(0)), None)
            if m is None:
                continue
            wrong = m.group(0)[:-1] + ("1" if m.group(0)[-1] != "1" else "2")
            cells[3] = held[:m.start()] + wrong + held[m.end():]
            bad = text.replace(line, "| " + " | ".join(cells) + " |")
            p = os.path.join(tmp, "planted.md")
            open(p, "w").write(bad)
            r = run(PY, tool, "check", csvdir, p)
            if r.returncode == 0 or wrong not in r.stderr:
                fail(f"a planted number ({m.group(0)} -> {wrong}) in claim {cells[0]} was not caught:\n{r.stderr}")
        # 2. A changed value in a CSV the table reads.
        cdir = os.path.join(tmp, "csv")
        shutil.copytree(csvdir, cdir)
        path = os.path.join(cdir, "unjam_body.csv")
        rows = open(path).read().split("\n")
        head = rows[0].split(",")
        j = head.index("F_u")
        cols = rows[1].split(",")
        cols[j] = repr(float(cols[j]) * 1.5)
        rows[1] = ",".join(cols)
        open(path, "w").write("\n".join(rows))
        r = run(PY, tool, "check", cdir, md)
        if r.returncode == 0 or "unjam_body.csv" not in r.stderr:
            fail("a changed F_u in unjam_body.csv was not caught:\n" + r.stderr)
        # 3. A CSV the table names is missing.
        shutil.rmtree(cdir)
        shutil.copytree(csvdir, cdir)
        os.remove(os.path.join(cdir, "body_t1.csv"))
        r = run(PY, tool, "check", cdir, md)
        if r.returncode == 0 or "body_t1.csv" not in r.stderr:
            fail("a missing body_t1.csv was not caught:\n" + r.stderr)
        # 4. A wrong sweep / CSV name in a row's data column.
        line = lines[2]
        cells = rp.split_row(line)
        cells[-1] = cells[-1].replace("`unjam_body`", "`unjam_bodyy`", 1)
        p = os.path.join(tmp, "planted.md")
        open(p, "w").write(text.replace(line, "| " + " | ".join(cells) + " |"))
        r = run(PY, tool, "check", csvdir, p)
        if r.returncode == 0 or "unjam_bodyy" not in r.stderr:
            fail("a wrong CSV name in claim 1's data column was not caught:\n" + r.stderr)
        # 5. A number typed into a template's text is refused.
        sys.modules.pop("reproduction")
        import reproduction as fresh
        fresh.ROWS[0] = fresh.ROWS[0][:3] + ("F_d^u 0.05 or " + fresh.ROWS[0][3],) + fresh.ROWS[0][4:]
        try:
            fresh.render(fresh.Data(csvdir))
        except fresh.TableError as e:
            if "0.05" not in str(e):
                fail(f"the typed number was refused with the wrong message: {e}")
        else:
            fail("a number typed into a cell's text was accepted")
    print("test_reproduce: the table matches its CSVs, and five planted faults are caught")


def quick(foamjam, root):
    sys.path.insert(0, os.path.join(root, "plots"))
    import reproduction as rp
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, OUT=tmp, FOAMJAM=os.path.abspath(foamjam))
        r = run("bash", os.path.join(root, "plots", "reproduce.sh"), "--quick", env=env)
        if r.returncode != 0:
            fail("reproduce.sh --quick failed:\n" + r.stdout[-4000:] + r.stderr[-4000:])
        for s in rp.TABLE_SWEEPS:
            if not os.path.exists(os.path.join(tmp, "csv", s + ".csv")):
                fail(f"reproduce.sh --quick wrote no csv/{s}.csv")
        for row in rp.ROWS:
            fig = os.path.join(tmp, "figures", "paper_body", os.path.basename(row[6]))
            if not os.path.exists(fig):
                fail(f"reproduce.sh --quick drew no {os.path.basename(row[6])} (claim {row[0]})")
        table_md = open(os.path.join(tmp, "table.md")).read()
        cells = sum(len(re.findall(r"n/a", ln)) for ln in table_md.split("\n"))
        rows_na = [ln.split(" | ")[0].strip("| ") for ln in table_md.split("\n") if "n/a" in ln]
        if rows_na != ["1b"]:
            fail(f"only claim 1b (sizes the quick sweeps do not run) may read n/a; these do: {rows_na}")
    print(f"test_reproduce: reproduce.sh --quick ran every sweep, CSV, figure and the table ({cells} n/a cells, claim 1b)")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "table":
        table(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "quick":
        quick(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)
