#!/usr/bin/env python3
"""Every command line of the project's tools shown in README.md and docs/ parses: each is run with
--parse-only (nb::run_app: exit 0 once CLI11 accepts the flags). Synopsis notation is read as a user
would: [optional] parts are included, of a|b alternatives the first is taken, '...' is dropped; shell
redirections, pipes and comments end the command. bench/*.sh scripts are checked to exist.

Usage: doc_commands.py --root SOURCE_DIR --build BUILD_DIR
"""
import argparse
import glob
import os
import re
import shlex
import subprocess
import sys

TOOL = re.compile(r"\s*(?:[A-Z_]+=\S+\s+)*(?:\S*/)?((?:nb|bench)_[a-z0-9_]+(?:\.sh)?)(?=\s|$)")
STOP = {">", ">>", "2>", "2>&1", "&&", "||", ";", "&"}


def commands(path):
    """(line number, text) of each tool command inside the file's fenced code blocks, continuations joined."""
    out, in_block, text, start = [], False, "", 0
    for number, line in enumerate(open(path, encoding="utf-8"), 1):
        if line.startswith("```"):
            in_block, text = not in_block, ""
            continue
        if not in_block:
            continue
        line = line.rstrip("\n")
        if text:
            text += " " + line.strip()
        elif TOOL.match(line):
            text, start = line.strip(), number
        else:
            continue
        if text.endswith("\\"):
            text = text[:-1]
            continue
        out.append((start, text))
        text = ""
    return out


def arguments(text):
    """The tool's name and the arguments a user would type for this line of synopsis."""
    tokens = shlex.split(text, comments=True)
    while "=" in tokens[0] and not tokens[0].startswith(("nb_", "bench_")) and "/" not in tokens[0]:
        tokens.pop(0)  # VAR=value before the command
    tool, args = os.path.basename(tokens[0]), []
    rest = iter(tokens[1:])
    for token in rest:
        if token in STOP or token.startswith((">", "2>")):
            break
        if token == "|":  # an alternative (or a pipe): drop what follows it
            next(rest, None)
            continue
        token = token.lstrip("[") if token.startswith("[") and not token.startswith('["') else token
        while token.endswith("]") and token.count("]") > token.count("["):
            token = token[:-1]
        token = token.split("|")[0]
        if token and token != "...":
            args.append(token)
    return tool, args


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--root", required=True)
    p.add_argument("--build", required=True)
    a = p.parse_args()
    binaries = {os.path.basename(f): f for f in glob.glob(os.path.join(a.build, "*", "**", "*"), recursive=True)
                if os.path.isfile(f) and os.access(f, os.X_OK) and os.path.basename(f).startswith(("nb_", "bench_"))}
    files = [os.path.join(a.root, "README.md")] + sorted(glob.glob(os.path.join(a.root, "docs", "**", "*.md"),
                                                                   recursive=True))
    checked, failures = 0, []
    for path in files:
        for number, text in commands(path):
            where = f"{os.path.relpath(path, a.root)}:{number}"
            tool, args = arguments(text)
            if tool.endswith(".sh"):
                if not os.access(os.path.join(a.root, "bench", tool), os.X_OK) and \
                        not os.access(os.path.join(a.root, "scripts", tool), os.X_OK):
                    failures.append(f"{where}: no executable script {tool}")
                checked += 1
                continue
            if tool.startswith("nb_tests_") or tool not in binaries:
                continue  # a test binary, or a tool this build does not have (NB_WITH_TORCH=OFF)
            r = subprocess.run([binaries[tool]] + args + ["--parse-only"], capture_output=True, text=True)
            checked += 1
            if r.returncode != 0:
                failures.append(f"{where}: {tool} {' '.join(args)}\n    {(r.stderr or r.stdout).strip()}")
    for f in failures:
        print(f)
    print(f"{checked} command lines checked, {len(failures)} fail")
    sys.exit(1 if failures or checked == 0 else 0)


if __name__ == "__main__":
    main()
