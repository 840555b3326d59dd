"""The type stub python/teleopbench.pyi matches the built module: it is what scripts/gen_python_stub.py writes now,
it declares every public name of the module and nothing the module lacks, and every method it declares exists.

Run by ctest (python_type_stub) with PYTHONPATH=<build>/python and TB_SOURCE_DIR=<repository>.
"""

import ast
import os
import subprocess
import sys
import unittest

import teleopbench

SOURCE_DIR = os.environ.get("TB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
STUB = os.path.join(SOURCE_DIR, "python", "teleopbench.pyi")
GENERATOR = os.path.join(SOURCE_DIR, "scripts", "gen_python_stub.py")
STUB_ONLY = {"LeafInputs"}  # a type alias for annotations, not a module attribute


def stub_tree():
    with open(STUB) as stub:
        return ast.parse(stub.read(), filename=STUB)


class TypeStubTest(unittest.TestCase):
    def test_the_committed_stub_is_what_the_generator_writes(self):
        result = subprocess.run([sys.executable, GENERATOR, "--check"], capture_output=True, text=True)
        self.assertEqual(result.returncode, 0, result.stderr)

    def test_the_stub_compiles(self):
        # compile() also catches what ast.parse does not, such as a parameter named twice.
        with open(STUB) as stub:
            compile(stub.read(), STUB, "exec", dont_inherit=True)

    def test_the_stub_declares_every_public_name_and_no_other(self):
        declared = set()
        for node in stub_tree().body:
            if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
                declared.add(node.name)
            elif isinstance(node, ast.AnnAssign):
                declared.add(node.target.id)
            elif isinstance(node, ast.Assign):
                declared.update(target.id for target in node.targets)
        public = {name for name in dir(teleopbench) if not name.startswith("_")}
        self.assertEqual(sorted(public - declared), [], "in the module, missing from the stub")
        self.assertEqual(sorted(declared - public - STUB_ONLY), [], "in the stub, missing from the module")

    def test_every_declared_method_exists(self):
        for node in stub_tree().body:
            if not isinstance(node, ast.ClassDef):
                continue
            cls = getattr(teleopbench, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    self.assertTrue(hasattr(cls, item.name), f"{node.name}.{item.name}")


if __name__ == "__main__":
    unittest.main()
