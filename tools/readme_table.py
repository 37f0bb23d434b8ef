"""Prints the README's variable table from modelDescription.xml (the FMU's
own interface, generated from src/fmi/table.rs):

    cargo xtask md > /tmp/md.xml && .venv/bin/python tools/readme_table.py /tmp/md.xml

tests/python/test_readme.py checks that README.md carries exactly this table."""
import sys
import xml.etree.ElementTree as ET


def table(xml_text: str) -> str:
    root = ET.fromstring(xml_text)
    lines = [
        "| vr | name | causality | type | unit | start | min | max | meaning |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for sv in root.find("ModelVariables"):
        c = list(sv)[0]
        cells = [
            sv.get("valueReference"),
            f"`{sv.get('name')}`",
            sv.get("causality", "local"),
            c.tag,
            c.get("unit", ""),
            c.get("start", ""),
            c.get("min", ""),
            c.get("max", ""),
            sv.get("description", ""),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(table(open(sys.argv[1]).read()))
