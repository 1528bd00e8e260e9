"""Citable and reproducible: the lock file, the one version, the files derived from CITATION.cff, the BibTeX.

- ``requirements.lock`` pins with ``==`` every dependency of ``[project] dependencies`` and of
  the ``test`` and ``book`` extras (the extras they name included), so a dependency added
  to pyproject.toml without relocking fails here.
- The version is written once, in pyproject.toml: ``hazardval.__version__``, CITATION.cff
  and .zenodo.json agree with it.
- CITATION.cff is the one place of the authors and the repository URL: .zenodo.json is
  generated from it, _config.yml agrees with it, and the cite page says what is unfilled.
- The slow test runs ``cffconvert --validate`` in a throwaway virtual environment
  (cffconvert pins a jsonschema older than jupyter's, so it cannot join the test extra).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import tomllib
import venv
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

import hazardval
from hazardval.book.citation import (CLASSIC_FIELDS, bibtex_entries, citation_status, load_citation, unfilled,
                                     zenodo_json)

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
LOCK = REPO / "requirements.lock"
REGENERATE = ("uv pip compile pyproject.toml --extra test --extra book --python-version 3.11 "
              "--python-platform x86_64-unknown-linux-gnu --generate-hashes -o requirements.lock")


# --- the lock file ------------------------------------------------------------------------


def declared(extras=("test", "book")) -> set:
    """The canonical names of the project's dependencies and of ``extras``, following ``hazardval[...]``."""
    project = PYPROJECT["project"]
    names, todo, seen = set(), list(project["dependencies"]), set()
    todo += [item for extra in extras for item in project["optional-dependencies"][extra]]
    while todo:
        requirement = Requirement(todo.pop())
        if canonicalize_name(requirement.name) == "hazardval":
            for extra in sorted(requirement.extras - seen):
                seen.add(extra)
                todo += project["optional-dependencies"][extra]
            continue
        names.add(canonicalize_name(requirement.name))
    return names


def locked() -> dict:
    """``{canonical name: Requirement}`` of every pinned line of the lock file."""
    pins = {}
    for line in LOCK.read_text().splitlines():
        text = line.split("#", 1)[0].strip().rstrip("\\").strip()
        if not text or text.startswith("-"):  # a comment, or a --hash continuation line
            continue
        requirement = Requirement(text)
        pins[canonicalize_name(requirement.name)] = requirement
    return pins


def test_the_lock_pins_every_declared_dependency_with_double_equals():
    pins = locked()
    missing = sorted(declared() - set(pins))
    assert not missing, f"not in requirements.lock: {missing}; regenerate it: {REGENERATE}"
    for name, requirement in pins.items():
        (spec,) = requirement.specifier  # exactly one specifier...
        assert spec.operator == "==", f"{name} is not pinned with ==: {requirement}"  # ...and it is ==
        assert not spec.version.endswith(".*"), requirement


def test_the_locked_versions_satisfy_pyproject():
    pins = locked()
    project = PYPROJECT["project"]
    for item in project["dependencies"] + [i for e in ("test", "book") for i in project["optional-dependencies"][e]]:
        requirement = Requirement(item)
        if canonicalize_name(requirement.name) != "hazardval":
            pinned = next(iter(pins[canonicalize_name(requirement.name)].specifier)).version
            assert requirement.specifier.contains(pinned, prereleases=True), f"{requirement} vs locked {pinned}"


def test_the_lock_says_how_to_regenerate_it_and_has_hashes_and_no_index():
    text = LOCK.read_text()
    head = "\n".join(text.splitlines()[:3])
    assert REGENERATE in head
    assert "--hash=sha256:" in text
    assert "--index-url" not in text and "--extra-index-url" not in text and "://" not in text
    readme = (REPO / "README.md").read_text()
    assert REGENERATE in readme


def test_the_extras_the_extras_name_are_followed():
    # test and book name hazardval[dask,calibrate]: their dependencies must be locked too.
    assert {"numpy", "scipy", "dask", "pytest", "jupyter-book"} <= declared()
    assert "hazardval" not in declared() and "hazardval" not in locked()


def test_ci_installs_from_the_lock_and_checks_the_environment():
    ci = (REPO / ".ci" / "run").read_text()
    lock_at, editable_at, check_at = (ci.index("pip install -q -r requirements.lock"),
                                      ci.index("pip install -q --no-deps -e ."), ci.index("pip check"))
    assert lock_at < editable_at < check_at
    assert 'pip install -q -e ".[test,book]"' not in ci


# --- one version ----------------------------------------------------------------------------


def test_the_version_is_written_once_and_everything_agrees():
    version = PYPROJECT["project"]["version"]
    assert hazardval.__version__ == version
    assert str(yaml.safe_load((REPO / "CITATION.cff").read_text())["version"]) == version
    assert json.loads((REPO / ".zenodo.json").read_text())["version"] == version
    assert "__version__ = \"" not in (REPO / "hazardval" / "__init__.py").read_text()  # read, never written


def test_the_changelog_keeps_a_changelog():
    text = (REPO / "CHANGELOG.md").read_text()
    assert text.startswith("# Changelog")
    assert "## [Unreleased]" in text
    assert re.search(rf"^## \[{re.escape(PYPROJECT['project']['version'])}\] - \d{{4}}-\d{{2}}-\d{{2}}$", text, re.M)


def test_the_license_is_mit_and_names_no_invented_holder():
    text = (REPO / "LICENSE").read_text()
    assert text.startswith("MIT License") and "Permission is hereby granted, free of charge" in text
    assert PYPROJECT["project"]["license"] == "MIT" == yaml.safe_load((REPO / "CITATION.cff").read_text())["license"]
    assert "the hazardval authors" in text


# --- CITATION.cff, the one place of the authors and the URL ------------------------------------


def test_zenodo_json_is_derived_from_the_citation_file():
    assert (REPO / ".zenodo.json").read_text() == zenodo_json(load_citation(REPO / "CITATION.cff")), \
        "regenerate it: python -m hazardval.book.citation"


def test_config_and_pyproject_agree_with_the_citation_file():
    cff = load_citation(REPO / "CITATION.cff")
    config = yaml.safe_load((REPO / "_config.yml").read_text())
    names = ", ".join(a.get("name") or f"{a['given-names']} {a['family-names']}" for a in cff["authors"])
    assert config["author"] == names, "_config.yml's author must be CITATION.cff's authors"
    assert config["repository"]["url"] == cff.get("repository-code", ""), \
        "_config.yml's repository.url must be CITATION.cff's repository-code"
    assert "authors" not in PYPROJECT["project"]  # CITATION.cff only


def test_unfilled_fields_are_named_with_the_file_to_edit():
    cff = load_citation(REPO / "CITATION.cff")
    status = citation_status(cff)
    if unfilled(cff):
        assert "Not filled in yet" in status and "CITATION.cff" in status
    filled = {**cff, "authors": [{"family-names": "Doe", "given-names": "J."}], "repository-code": "https://x.test/r"}
    assert unfilled(filled) == [] and citation_status(filled) is None
    assert unfilled({**cff, "authors": [{"name": "hazardval developers"}]})[0] == "authors"
    assert unfilled({**filled, "repository-code": None}) == ["repository-code"]
    assert "```{hazardval-citation-status}" in (REPO / "book" / "cite.md").read_text()


def test_zenodo_creators_follow_the_authors():
    cff = load_citation(REPO / "CITATION.cff")
    person = {"family-names": "Doe", "given-names": "J.", "orcid": "https://orcid.org/0000-0000-0000-0000"}
    people = {**cff, "authors": [person], "repository-code": "https://x.test/r"}
    meta = json.loads(zenodo_json(people))
    assert meta["creators"] == [{"name": "Doe, J.", "orcid": "0000-0000-0000-0000"}]
    assert meta["related_identifiers"][0]["identifier"] == "https://x.test/r"


# --- the classic-BibTeX entry ---------------------------------------------------------------


def test_both_companion_entries_parse_and_the_misc_uses_only_classic_fields():
    from pybtex.database import parse_string

    entries = bibtex_entries(load_citation(REPO / "CITATION.cff"))
    software = next(iter(parse_string(entries["software"], "bibtex").entries.values()))
    misc = next(iter(parse_string(entries["classic"], "bibtex").entries.values()))
    assert software.type == "software" and misc.type == "misc"
    assert {"howpublished", "note", "title", "year"} <= set(misc.fields)
    assert set(f.lower() for f in misc.fields) <= CLASSIC_FIELDS, set(misc.fields) - CLASSIC_FIELDS
    assert set(misc.persons) == {"author"}
    assert PYPROJECT["project"]["version"] in misc.fields["note"]
    assert '"' not in misc.fields["title"]  # LaTeX quotes (``...''), not the straight ones


def test_the_misc_entry_gives_the_url_once_it_is_filled_in():
    from pybtex.database import parse_string

    cff = {**load_citation(REPO / "CITATION.cff"), "repository-code": "https://x.test/r"}
    misc = next(iter(parse_string(bibtex_entries(cff)["classic"], "bibtex").entries.values()))
    assert misc.fields["howpublished"] == r"\url{https://x.test/r}"


def test_the_cite_page_shows_the_classic_entry():
    page = (REPO / "book" / "cite.md").read_text()
    assert "```{hazardval-bibtex} classic" in page and "ieeetr" in page
    assert "@misc{" not in page  # generated, never typed in


# --- cffconvert --validate (slow: a throwaway virtual environment) ------------------------------


@pytest.mark.slow
def test_cffconvert_validates_the_citation_file(tmp_path):
    env = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env)
    python = env / "bin" / "python"
    install = subprocess.run([str(python), "-m", "pip", "install", "-q", "cffconvert>=2,<3"], capture_output=True,
                             text=True, timeout=600)
    if install.returncode != 0:
        reason = f"pip could not install cffconvert: {(install.stderr.strip().splitlines() or ['?'])[-1]}"
        if os.environ.get("CI") == "true":
            pytest.fail(reason)
        print(reason)
        pytest.skip(reason)
    done = subprocess.run([str(env / "bin" / "cffconvert"), "--validate", "-i", str(REPO / "CITATION.cff")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
