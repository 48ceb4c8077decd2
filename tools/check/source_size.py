#!/usr/bin/env python3
"""Lists the project's source files over a line limit and its functions over a length limit.

    python3 tools/check/source_size.py [--max-file-lines 800] [--max-function-lines 150]
                                       [--allow LIST] [--root DIR] PATH...

PATH: files or folders (relative to --root, the repository by default) searched for C++ (.h, .hpp,
.cc, .cpp) and Python (.py) files. Prints one line per finding,

    path: file is N lines (limit 800)
    path:LINE: function NAME is N lines (limit 150)

and exits 1 when a finding is not in the allow-list or an allow-list entry no longer matches a
finding (so the list only shrinks), 0 otherwise. The allow-list (--allow) holds one entry per line,
`path` for a file or `path:NAME` for a function (NAME as printed), `#` starting a comment.

How a length is measured:
  file      its number of lines;
  function  the lines from the one holding its body's `{` to the one holding the matching `}`
            (C++), or from its `def` to its last line (Python, by the ast module: exact).

How C++ functions are found (no compiler, no dependencies): comments, string and character
literals and preprocessor lines are blanked first; then every `{` is classified by the text
before it back to the previous `;`, `{` or `}` (its head): `namespace ...` and `extern "C"` open a
namespace, `class|struct|union|enum NAME ...` without parentheses a class; a head ending in `)`
(after stripping const, noexcept, override, final, mutable, ref-qualifiers, a trailing return type
and a constructor's initializer list) whose name is not if/for/while/switch/catch opens a function
when no function encloses it. Braces inside a function only count for the matching, so lambdas and
local classes are part of their function. Known limits: a constructor whose initializer list
brace-initialises a member (`a_{x}`) is seen from that brace on, so its body may be missed or
named after the last member; a function-like macro ending in `)` before a block is taken for a
function; raw string literals with `)"` inside are blanked too early. None of these occur in the
project's code today.
"""

import argparse
import ast
import os
import re
import sys

CPP_SUFFIXES = (".h", ".hpp", ".cc", ".cpp")
PY_SUFFIXES = (".py",)
CONTROL = {"if", "for", "while", "switch", "catch", "do", "else", "try", "return", "sizeof"}


def blank_cpp(text):
    """text with comments, string/char literals and preprocessor lines replaced by spaces
    (newlines kept, so positions and line numbers stay)."""
    out = list(text)
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c == "#":
            # A preprocessor line, with its backslash continuations.
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out[i] = " "
                    i += 2
                    continue
                out[i] = " "
                i += 1
            continue
        if c == "\n":
            line_start = True
            i += 1
            continue
        if c not in " \t":
            line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out[i] = " "
                i += 1
            continue
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            for k in range(i, end):
                if text[k] != "\n":
                    out[k] = " "
            i = end
            continue
        raw = re.match(r'R"([^()\\ ]{0,16})\(', text[i:i + 20])
        if raw and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            close = ")" + raw.group(1) + '"'
            end = text.find(close, i + raw.end())
            end = n if end < 0 else end + len(close)
            for k in range(i, end):
                if text[k] != "\n":
                    out[k] = " "
            i = end
            continue
        if c in "\"'":
            # A digit separator (1'000'000) is not a character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                i += 1
                continue
            k = i + 1
            while k < n and text[k] != c and text[k] != "\n":
                k += 2 if text[k] == "\\" else 1
            for j in range(i, min(k + 1, n)):
                if text[j] != "\n":
                    out[j] = " "
            i = k + 1
            continue
        i += 1
    return "".join(out)


def strip_initializer_list(head):
    """The head up to a constructor's initializer list (`) : a_(x), b_(y)`): cut at the first `:`
    at parenthesis depth 0 that follows a `)` and is not part of `::`."""
    depth = 0
    seen_close = False
    for k, c in enumerate(head):
        if c in "(<[":
            depth += 1
        elif c in ")>]":
            depth -= 1
            if c == ")" and depth == 0:
                seen_close = True
        elif c == ":" and depth == 0 and seen_close:
            if head[k + 1:k + 2] == ":" or head[k - 1:k] == ":":
                continue
            return head[:k]
    return head


QUALIFIERS = re.compile(r"(\s*(const|noexcept|override|final|mutable|volatile|&&|&|throw\s*\(\s*\))\s*)+$")
TRAILING_RETURN = re.compile(r"\)\s*(const\s*)?(noexcept\s*)?->\s*[\w:<>,\s*&]+$")
NAME = re.compile(r"(operator\s*\(\s*\)|operator\s*[^\w\s(]+|~?[A-Za-z_][\w:~]*(<[^()]*>)?)\s*$")


def function_name(head):
    """The function's name when `head` (the text before a `{`) is a function's, else None."""
    head = strip_initializer_list(" ".join(head.split()))
    head = TRAILING_RETURN.sub(")", head)
    head = QUALIFIERS.sub("", head)
    head = head.rstrip()
    if not head.endswith(")"):
        return None
    depth = 0
    for k in range(len(head) - 1, -1, -1):
        if head[k] == ")":
            depth += 1
        elif head[k] == "(":
            depth -= 1
            if depth == 0:
                before = head[:k]
                if before.rstrip().endswith("]"):
                    return "lambda"
                match = NAME.search(before)
                if not match:
                    return None
                name = match.group(1).replace(" ", "")
                if name.split("::")[-1] in CONTROL:
                    return None
                return name
    return None


def cpp_functions(text):
    """(name, first line, lines) of every function body not inside another function."""
    code = blank_cpp(text)
    stack = []  # kinds of the open blocks: "namespace", "class", "function", "other"
    found = []
    head_start = 0
    for k, c in enumerate(code):
        if c in ";":
            head_start = k + 1
        elif c == "{":
            head = code[head_start:k]
            in_function = "function" in stack
            kind = "other"
            if not in_function:
                flat = " ".join(head.split())
                if re.search(r"\bnamespace\b", flat) or re.fullmatch(r"extern\s*", flat):
                    kind = "namespace"
                elif re.search(r"\b(class|struct|union|enum)\b[^()]*$", flat):
                    kind = "class"
                else:
                    name = function_name(head)
                    if name is not None:
                        kind = "function"
                        found.append([name, code.count("\n", 0, k) + 1, k])
            stack.append(kind)
            head_start = k + 1
        elif c == "}":
            if stack:
                kind = stack.pop()
                if kind == "function" and "function" not in stack:
                    name, line, _ = found[-1]
                    found[-1] = (name, line, code.count("\n", 0, k) + 1 - line + 1)
            head_start = k + 1
    return [f for f in found if len(f) == 3 and isinstance(f, tuple)]


def python_functions(text, path):
    """(name, first line, lines) of every function and method of a Python file."""
    try:
        tree = ast.parse(text, filename=path)
    except SyntaxError as error:
        raise SystemExit(f"{path}:{error.lineno}: cannot parse as Python: {error.msg}")
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            found.append((node.name, node.lineno, node.end_lineno - node.lineno + 1))
    return found


def source_files(root, paths):
    for path in paths:
        full = os.path.join(root, path)
        if os.path.isfile(full):
            yield os.path.relpath(full, root)
            continue
        if not os.path.isdir(full):
            raise SystemExit(f"{path}: no such file or folder under {root}")
        for folder, dirs, files in os.walk(full):
            dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d != "__pycache__")
            for name in sorted(files):
                if name.endswith(CPP_SUFFIXES + PY_SUFFIXES):
                    yield os.path.relpath(os.path.join(folder, name), root)


def findings(root, paths, max_file_lines, max_function_lines):
    """(key, message) of every file and function over its limit; key is the allow-list entry."""
    out = []
    for path in source_files(root, paths):
        with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
            text = f.read()
        lines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
        if lines > max_file_lines:
            out.append((path, f"{path}: file is {lines} lines (limit {max_file_lines})"))
        functions = python_functions(text, path) if path.endswith(PY_SUFFIXES) else cpp_functions(text)
        for name, line, length in functions:
            if length > max_function_lines:
                out.append((f"{path}:{name}",
                            f"{path}:{line}: function {name} is {length} lines "
                            f"(limit {max_function_lines})"))
    return out


def read_allow_list(path):
    entries = []
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            entry = line.split("#", 1)[0].strip()
            if entry:
                entries.append((entry, number))
    return entries


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="+", help="files or folders, relative to --root")
    parser.add_argument("--root", default=os.path.join(os.path.dirname(__file__), "..", ".."),
                        help="the repository (default: two folders above this script)")
    parser.add_argument("--max-file-lines", type=int, default=800)
    parser.add_argument("--max-function-lines", type=int, default=150)
    parser.add_argument("--allow", help="allow-list: `path` or `path:FUNCTION` per line")
    args = parser.parse_args(argv)
    root = os.path.abspath(args.root)
    found = findings(root, args.paths, args.max_file_lines, args.max_function_lines)
    allowed = read_allow_list(args.allow) if args.allow else []
    allowed_keys = {entry for entry, _ in allowed}
    found_keys = {key for key, _ in found}
    failed = False
    for key, message in found:
        if key in allowed_keys:
            print(f"{message} [allowed]")
        else:
            print(message)
            failed = True
    for entry, number in allowed:
        if entry not in found_keys:
            print(f"{args.allow}:{number}: '{entry}' is within its limit now: remove it from the list")
            failed = True
    if not found:
        print(f"no file over {args.max_file_lines} lines, no function over "
              f"{args.max_function_lines} lines")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
