#!/usr/bin/env python3
"""Validates assembly documents against docs/assembly.schema.json (JSON Schema Draft 2020-12).

Usage: jsonschema_check.py SCHEMA DOCUMENT...

Prints one line per check, `PASS: ...` or `FAIL: ...` (with the errors indented below), checking
the schema itself first. Exits 0 if every check passed, 1 otherwise. Interop checks only: flexasm's
own validation lives in the Rust code.
"""

import json
import sys

from jsonschema import Draft202012Validator
from jsonschema.exceptions import SchemaError


def main(argv):
    if len(argv) < 2:
        print("usage: jsonschema_check.py SCHEMA DOCUMENT...", file=sys.stderr)
        return 2
    schema_path, docs = argv[0], argv[1:]
    failed = 0
    try:
        with open(schema_path, encoding="utf-8") as f:
            schema = json.load(f)
        declared = schema.get("$schema")
        if declared != "https://json-schema.org/draft/2020-12/schema":
            raise SchemaError(f"$schema is {declared!r}, expected Draft 2020-12")
        Draft202012Validator.check_schema(schema)
        print(f"PASS: {schema_path} is a valid Draft 2020-12 schema")
    except (OSError, ValueError, SchemaError) as e:
        print(f"FAIL: {schema_path} is not a valid Draft 2020-12 schema: {e}")
        return 1
    validator = Draft202012Validator(schema)
    for path in docs:
        try:
            with open(path, encoding="utf-8") as f:
                doc = json.load(f)
        except (OSError, ValueError) as e:
            print(f"FAIL: {path}: not JSON: {e}")
            failed += 1
            continue
        errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.absolute_path))
        if errors:
            failed += 1
            print(f"FAIL: {path}: {len(errors)} schema error(s)")
            for e in errors[:20]:
                where = "/" + "/".join(str(p) for p in e.absolute_path)
                print(f"      at {where}: {e.message}")
        else:
            print(f"PASS: {path} matches {schema_path}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
