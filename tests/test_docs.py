"""Every section of docs/model.md that the repository cites exists as a heading there.

Code, parameter files, tests, the workflow and the docs cite the model document as "docs/model.md §8.3"
(before the citations were repointed: "MODEL.md §8.3", also "MODEL §4.2"), and inside a file that cites
it a bare "§8.3" means the same document. A bare "§" that follows the name of another document
("paper §3", "EXUDYN_NOTES §4") belongs to that document and is not checked, and neither are the
numbers listed after it ("EXUDYN_NOTES.md §0, §5.2").

Forms understood: "§8.3", "§4.4-4.5", "§13.1-2" (= 13.1 to 13.2), "§2-8", "§§7.2, 7.3", "§6.3/§6.4",
"§8.4-§8.5", "§14 ambiguity 6" (checks §14), "§A" and "Appendix A". A range is checked at its two ends.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODEL_DOC = ROOT / "docs" / "model.md"

TEXT_SUFFIXES = {".py", ".yaml", ".yml", ".md", ".smk", ".rst", ".toml", ".txt", ".cfg", ".ini"}
TEXT_NAMES = {"Snakefile"}
SKIP_DIRS = {".git", "results", "logs", ".snakemake", "__pycache__", ".pytest_cache", ".ruff_cache"}

OTHER_DOCS = {"paper", "paper's", "EXUDYN_NOTES", "EXUDYN_NOTES.md", "STYLE.md", "issue"}
"""Words that name another document right before a "§": its sections are not checked here."""

_NUM = r"\d+(?:\.\d+)?"
_SEC = re.compile(rf"(§§?)\s*({_NUM}|[A-C]\b)")
_RANGE_TAIL = re.compile(rf"\s*[-–]\s*({_NUM})")
_LIST_TAIL = re.compile(rf"\s*(?:,|and)\s*({_NUM})(?:\s*[-–]\s*({_NUM}))?")
_APPENDIX = re.compile(r"(?:docs/model\.md|MODEL\.md)\s+Appendix\s+([A-C])\b")
_SEPARATORS = re.compile(r"^[\s,/\-–]*(?:and)?[\s,/\-–]*$")
_HEADING = re.compile(r"^#{1,6}\s+(?:(\d+(?:\.\d+)*)\.?\s|Appendix\s+([A-C])\b)")


@dataclass(frozen=True)
class Citation:
    """One cited section: where it is cited and the section id ("8.3", "13", "A")."""

    path: str
    line: int
    section: str
    text: str


def _expand(first: str, last: str | None) -> list[str]:
    """The ends of a cited range: "13.1"-"2" -> 13.1, 13.2; "2"-"8" -> 2, 8; no range -> [first]."""
    if last is None:
        return [first]
    if "." in first and "." not in last:
        last = f"{first.split('.')[0]}.{last}"
    return [first, last]


def _preceding_word(text: str) -> str:
    words = text.split()
    return words[-1].strip("([{'\"`*:;,") if words else ""


def citations_in_line(line: str) -> list[str]:
    """Section ids of the model document cited in one line of text, in order (see the module docstring)."""
    found: list[str] = []
    prev_end = None
    prev_is_model = False
    for m in _SEC.finditer(line):
        before = line[prev_end : m.start()] if prev_end is not None else None
        if before is not None and _SEPARATORS.match(before):
            is_model = prev_is_model  # a list continues: same document as the previous "§"
        else:
            word = _preceding_word(line[: m.start()])
            is_model = word not in OTHER_DOCS
        sections = [m.group(2)]
        end = m.end()
        if m.group(2)[0].isdigit():
            tail = _RANGE_TAIL.match(line, end)
            if tail:
                sections = _expand(m.group(2), tail.group(1))
                end = tail.end()
            if m.group(1) == "§§":
                while tail := _LIST_TAIL.match(line, end):
                    sections += _expand(tail.group(1), tail.group(2))
                    end = tail.end()
        if is_model:
            found += sections
        prev_end, prev_is_model = end, is_model
    found += _APPENDIX.findall(line)
    return found


def model_sections(text: str) -> list[str]:
    """Section ids of the headings of a model document ("0", "8.3", "A"), in order."""
    out = []
    for line in text.splitlines():
        m = _HEADING.match(line)
        if m:
            out.append(m.group(1) or m.group(2))
    return out


def repository_files(root: Path = ROOT) -> list[Path]:
    """The repository's text files: the tracked ones (git), else every file outside generated folders."""
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "ls-files", "-z"], capture_output=True, check=True, text=True
        ).stdout
        files = [root / p for p in out.split("\0") if p]
    except (OSError, subprocess.CalledProcessError):
        files = [p for p in root.rglob("*") if not SKIP_DIRS.intersection(p.relative_to(root).parts)]
    return sorted(p for p in files if p.is_file() and (p.suffix in TEXT_SUFFIXES or p.name in TEXT_NAMES))


def find_citations(files: list[Path], root: Path = ROOT) -> list[Citation]:
    """Every citation of the model document in the given files."""
    out = []
    for path in files:
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except UnicodeDecodeError:
            continue
        for i, line in enumerate(lines, start=1):
            if "§" not in line and "Appendix" not in line:
                continue
            for sec in citations_in_line(line):
                out.append(Citation(str(path.relative_to(root)), i, sec, line.strip()))
    return out


def missing_sections(cites: list[Citation], sections: list[str]) -> list[str]:
    """One message per citation whose section has no heading ("path:line: §X ...")."""
    have = set(sections)
    return [
        f"{c.path}:{c.line}: cites §{c.section}, which has no heading in docs/model.md ({c.text[:100]})"
        for c in cites
        if c.section not in have
    ]


# ---------------------------------------------------------------------------------------------------------
# The repository


def test_model_document_headings_are_numbered_once():
    sections = model_sections(MODEL_DOC.read_text(encoding="utf-8"))
    for major in [str(n) for n in range(16)] + ["A", "B", "C"]:
        assert major in sections, f"docs/model.md has no heading for §{major}"
    dup = sorted({s for s in sections if sections.count(s) > 1})
    assert not dup, f"docs/model.md: section numbers used by more than one heading: {dup}"


def test_every_cited_section_exists():
    files = [p for p in repository_files() if p != Path(__file__).resolve()]  # not this file's examples
    cites = find_citations(files)
    assert len(cites) > 50, f"only {len(cites)} citations found: is the scanner broken?"
    problems = missing_sections(cites, model_sections(MODEL_DOC.read_text(encoding="utf-8")))
    assert not problems, "cited sections missing in docs/model.md:\n" + "\n".join(problems)


# ---------------------------------------------------------------------------------------------------------
# The scanner itself


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ('"""Roller-track contact law (MODEL.md §7), pure numba.', ["7"]),
        ("cut vector (MODEL.md §7.2-7.3).", ["7.2", "7.3"]),
        ("| A | MODEL.md §2-8 (L8590-8617, L6426-6754) |", ["2", "8"]),
        ("# keys as the code (MODEL.md §9.2, §13.1-2).", ["9.2", "13.1", "13.2"]),
        ("see docs/model.md §§7.2, 7.3 and the tests", ["7.2", "7.3"]),
        ("frames (docs/model.md §6.3/§6.4)", ["6.3", "6.4"]),
        ("against §8.4-§8.5 written out verbatim", ["8.4", "8.5"]),
        ("Soil-rubber split rule (MODEL.md §14 ambiguity 6)", ["14"]),
        ("mass_kg: 149.4   # MODEL §3, .mo L8595", ["3"]),
        ("# MODEL.md §11, .mo L8453-8457, L8703.", ["11"]),
        ("grouser data (MODEL.md Appendix A)", ["A"]),
        ("the layout (docs/model.md §A)", ["A"]),
        ("# commanded:   # paper §3: steps of V and omega", []),
        ("# (EXUDYN_NOTES.md §0, §5.2). Measured on this model", []),
        ("trapezoidal rule (EXUDYN_NOTES §4); the split of §14.6", ["14.6"]),
        ("no section sign here, 13.1-2", []),
    ],
)
def test_citation_forms(line, expected):
    assert citations_in_line(line) == expected


def test_headings_are_read_with_and_without_a_trailing_dot():
    text = "# Title\n## 0. Scope\n### 8.3 Shear\n## 13. Items\n### 13.1 Units\n## Appendix A. Layout\n"
    assert model_sections(text) == ["0", "8.3", "13", "13.1", "A"]


def test_a_missing_section_is_reported_by_file_and_line(tmp_path):
    src = tmp_path / "law.py"
    src.write_text('"""Law.\n\nShear as in docs/model.md §8.3; bulldozing (MODEL.md §8.9).\n"""\n')
    cites = find_citations([src], root=tmp_path)
    assert [(c.line, c.section) for c in cites] == [(3, "8.3"), (3, "8.9")]
    problems = missing_sections(cites, model_sections("## 8. Contact\n### 8.3 Shear\n"))
    assert len(problems) == 1
    assert problems[0].startswith("law.py:3: cites §8.9")


# ---------------------------------------------------------------------------------------------------------
# Numbers printed in docs/model.md that have a home in params/


def test_appendix_a_table_is_the_spec():
    """Appendix A prints the layout and grouser arrays of the as_published spec (to its printed digits)."""
    from bunker.spec import load_vehicle

    text = MODEL_DOC.read_text(encoding="utf-8")
    appendix = text[text.index("## Appendix A") : text.index("## Appendix B")]
    rows = [line.split("|")[1:-1] for line in appendix.splitlines() if re.match(r"^\| \d+ \|", line)]
    tr = load_vehicle("as_published").track
    assert len(rows) == tr.n
    for i, cells in enumerate(rows):
        c = [x.strip() for x in cells]
        assert int(c[0]) == i + 1
        got = [float(c[1]), float(c[2]), float(c[3]), float(c[5]), float(c[6]), float(c[7])]
        want = [*tr.layout_xz[i], tr.layout_pitch[i], tr.grouser_cm1[i], tr.grouser_cm2[i], tr.grouser_lg[i]]
        assert got == pytest.approx(want, abs=6e-7), f"Appendix A row {i + 1}"
        flags = (c[4] == "Y", c[8] == "T", c[9] == "T")
        assert flags == (bool(tr.grouser_has[i]), bool(tr.grouser_fr[i]), bool(tr.grouser_fl[i])), i + 1
