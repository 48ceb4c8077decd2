"""tools/check/source_size.py: function lengths of C++ and Python snippets, file lengths, the
allow-list (an allowed finding passes, a new one or a stale entry fails)."""

import io
import os
import sys
import tempfile
import unittest
from contextlib import redirect_stdout

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tools", "check"))
import source_size  # noqa: E402


def lengths(text):
    return {name: length for name, _, length in source_size.cpp_functions(text)}


class CppFunctions(unittest.TestCase):
    def test_free_function_counts_brace_to_brace(self):
        text = "int f(int a,\n      int b) {\n  return a;\n}\n"
        self.assertEqual(source_size.cpp_functions(text), [("f", 2, 3)])

    def test_braces_in_comments_strings_and_characters_do_not_count(self):
        text = ('void f() {\n  // }\n  const char* s = "}}";\n  char c = \'}\';\n'
                '  /* { */\n}\nvoid g() {\n}\n')
        self.assertEqual(lengths(text), {"f": 6, "g": 2})

    def test_lambdas_blocks_and_local_classes_belong_to_their_function(self):
        text = ("void f() {\n  auto l = [](int x) {\n    return x;\n  };\n  if (true) {\n  }\n"
                "  struct Local {\n    int g() { return 1; }\n  };\n}\n")
        self.assertEqual(lengths(text), {"f": 10})

    def test_namespaces_classes_and_qualified_names(self):
        text = ("namespace a {\nnamespace {\nstruct S {\n  int v() const { return 1; }\n"
                "  S() : x_(1) {\n  }\n  int x_;\n};\n}  // namespace\n"
                "std::string S2::Name(int k) const noexcept {\n  return {};\n}\n"
                "bool operator()(int) {\n  return true;\n}\n"
                "auto Trailing() -> std::vector<int> {\n  return {};\n}\n}\n")
        self.assertEqual(lengths(text), {"v": 1, "S": 2, "S2::Name": 3, "operator()": 3,
                                         "Trailing": 3})

    def test_control_statements_enums_and_initialisers_are_not_functions(self):
        text = ("enum class E { kA, kB };\nconst int kTable[] = {1, 2};\n"
                "struct P { int a; } p = {1};\n#define M(x) { x }\n"
                "template <class T> struct Q {\n  T t{};\n};\n")
        self.assertEqual(lengths(text), {})

    def test_raw_strings_are_blanked(self):
        text = 'void f() {\n  const char* s = R"(}{)";\n}\n'
        self.assertEqual(lengths(text), {"f": 3})


class PythonFunctions(unittest.TestCase):
    def test_functions_and_methods_from_def_to_last_line(self):
        text = "def f():\n    return 1\n\n\nclass C:\n    def m(self):\n        x = 1\n        return x\n"
        self.assertEqual(sorted(source_size.python_functions(text, "x.py")),
                         [("f", 1, 2), ("m", 6, 3)])


class Findings(unittest.TestCase):
    def setUp(self):
        self.root = tempfile.mkdtemp()
        os.makedirs(os.path.join(self.root, "src"))
        body = "".join(f"  x += {i};\n" for i in range(10))
        with open(os.path.join(self.root, "src", "long.cc"), "w") as f:
            f.write("void Long() {\n" + body + "}\nvoid Short() {\n}\n")
        with open(os.path.join(self.root, "src", "tool.py"), "w") as f:
            f.write("def run():\n" + "    pass\n" * 3)

    def run_main(self, *args):
        out = io.StringIO()
        with redirect_stdout(out):
            code = source_size.main(["--root", self.root, *args, "src"])
        return code, out.getvalue()

    def allow(self, *entries):
        path = os.path.join(self.root, "allow.txt")
        with open(path, "w") as f:
            f.write("# comment\n" + "".join(e + "  # why\n" for e in entries))
        return path

    def test_limits(self):
        code, out = self.run_main("--max-function-lines", "11", "--max-file-lines", "20")
        self.assertEqual(code, 1)
        self.assertIn("src/long.cc:1: function Long is 12 lines (limit 11)", out)
        self.assertNotIn("Short", out)
        code, out = self.run_main("--max-function-lines", "12", "--max-file-lines", "13")
        self.assertEqual(code, 1)
        self.assertIn("src/long.cc: file is 14 lines (limit 13)", out)
        self.assertEqual(self.run_main("--max-function-lines", "12")[0], 0)
        code, out = self.run_main("--max-function-lines", "3")
        self.assertIn("src/tool.py:1: function run is 4 lines (limit 3)", out)

    def test_allow_list(self):
        allow = self.allow("src/long.cc:Long")
        code, out = self.run_main("--max-function-lines", "11", "--allow", allow)
        self.assertEqual(code, 0, out)
        self.assertIn("[allowed]", out)
        code, out = self.run_main("--max-function-lines", "12", "--allow", allow)
        self.assertEqual(code, 1)
        self.assertIn("'src/long.cc:Long' is within its limit now", out)


if __name__ == "__main__":
    unittest.main()
