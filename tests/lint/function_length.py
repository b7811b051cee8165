#!/usr/bin/env python3
"""Lists C++ functions longer than a limit (default 80 lines, signature to closing brace).

Usage: function_length.py [--max N] [--exclude-tests] ROOT...
Exit 1 if any function is longer, naming file, line, length and name; 0 otherwise.

A function is a brace block opened at namespace or class scope whose head holds a parameter
list; lambdas and blocks inside a function count toward that function. Comments, string and
character literals are blanked first, so braces inside them do not count.
"""
import argparse
import os
import re
import sys

SCOPE_WORDS = re.compile(r"\b(namespace|class|struct|union|enum|extern)\b")
CONTROL = re.compile(r"^\s*(if|for|while|switch|catch|do|else|try)\b")


def blank(text):
    """Replaces comments and literals by spaces, keeping newlines (so line numbers hold)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i)); i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j])); i = j
        elif c == 'R' and text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j])); i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                out.append(" "); i += 1; continue
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (min(j, n) - i - 1) + c); i = j + 1
        else:
            out.append(c); i += 1
    return "".join(out)


def functions(text):
    """Yields (start_line, end_line, name) of every function body at namespace/class scope."""
    code = blank(text)
    stack = []  # for each open brace: 'scope', 'func' or 'other'
    head_start = 0  # offset where the current declaration's head starts
    func_open = None
    for i, c in enumerate(code):
        if c in ";}" and (not stack or stack[-1] == "scope"):
            head_start = i + 1
        if c == "{":
            if stack and stack[-1] != "scope":
                stack.append("inner"); continue
            head = code[head_start:i]
            flat = " ".join(head.split())
            if SCOPE_WORDS.search(flat) and "(" not in flat.split("{")[0]:
                stack.append("scope")
            elif "(" in flat and not CONTROL.match(flat) and not re.search(r"=\s*$", flat):
                stack.append("func")
                name = re.findall(r"([~\w:<>]+)\s*\(", flat)
                start = code.count("\n", 0, head_start + len(head) - len(head.lstrip())) + 1
                func_open = (start, name[0] if name else "?")
            else:
                stack.append("inner")
            head_start = i + 1
        elif c == "}":
            kind = stack.pop() if stack else "scope"
            if kind == "func" and func_open:
                yield func_open[0], code.count("\n", 0, i) + 1, func_open[1]
                func_open = None
            if not stack or stack[-1] == "scope":
                head_start = i + 1
        elif c == ":" and stack and stack[-1] == "scope":
            # access specifiers end a head: "public:" but not "a::b"
            if code[i - 1] != ":" and code[i + 1:i + 2] != ":":
                prev = code[head_start:i].strip()
                if prev in ("public", "private", "protected"):
                    head_start = i + 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max", type=int, default=80)
    ap.add_argument("--exclude-tests", action="store_true",
                    help="skip *_test.cpp and files under tests/")
    ap.add_argument("roots", nargs="+")
    args = ap.parse_args()
    long_ones = []
    for root in args.roots:
        for dirpath, dirs, files in os.walk(root):
            dirs[:] = [d for d in dirs if not d.startswith(".") and d != "build"]
            for f in sorted(files):
                if not f.endswith((".cpp", ".hpp", ".h", ".c", ".cc")):
                    continue
                path = os.path.join(dirpath, f)
                if args.exclude_tests and (f.endswith("_test.cpp") or
                                           os.sep + "tests" + os.sep in os.sep + path):
                    continue
                with open(path, encoding="utf-8", errors="replace") as fh:
                    text = fh.read()
                for start, end, name in functions(text):
                    if end - start + 1 > args.max:
                        long_ones.append((path, start, end - start + 1, name))
    for path, start, length, name in sorted(long_ones, key=lambda t: -t[2]):
        print(f"{path}:{start}: {name} is {length} lines (limit {args.max})")
    if long_ones:
        print(f"{len(long_ones)} function(s) over {args.max} lines", file=sys.stderr)
        return 1
    print(f"no function over {args.max} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())
