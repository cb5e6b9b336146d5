"""Each .fmu archive: portable relative paths, plain stored or deflated entries, the FMI 2.0 layout."""

from __future__ import annotations

import re
import stat
import zipfile


def test_archive_paths_are_relative_and_portable(fmu):
    with zipfile.ZipFile(fmu.path) as archive:
        names = [info.orig_filename for info in archive.infolist()]

    def portable(name: str) -> bool:
        absolute = name.startswith("/") or re.match(r"^[A-Za-z]:", name)
        return not (absolute or name.startswith("./") or "\\" in name or ".." in name.split("/"))

    bad = [n for n in names if not portable(n)]
    assert bad == [], f"non-portable paths: {bad}"


def test_archive_entries_are_stored_or_deflated_plain_files(fmu):
    with zipfile.ZipFile(fmu.path) as archive:
        for info in archive.infolist():
            assert info.compress_type in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED), info
            assert not info.flag_bits & 0x1, f"{info.filename} is encrypted"
            assert not stat.S_ISLNK(info.external_attr >> 16), f"{info.filename} is a symlink"
        assert archive.testzip() is None


def test_archive_layout(fmu):
    """The model identifier is the FMU's name; the description, the Linux binary and an HTML documentation page."""
    identifier = fmu.model_description.coSimulation.modelIdentifier
    assert identifier == fmu.name
    with zipfile.ZipFile(fmu.path) as archive:
        names = set(archive.namelist())
        assert "modelDescription.xml" in names
        assert f"binaries/linux64/{identifier}.so" in names
        assert "documentation/index.html" in names
        documentation = archive.read("documentation/index.html").decode("utf-8")
    assert "<html" in documentation.lower(), "documentation/index.html is not an HTML page"


def test_documentation_states_the_capabilities_the_description_declares(fmu):
    """The page's opening says what an importer gets (Model Exchange or not, how many states,
    instances per process): generated from the description, so it cannot contradict it."""
    md = fmu.model_description
    with zipfile.ZipFile(fmu.path) as archive:
        page = archive.read("documentation/index.html").decode("utf-8")
    if md.modelExchange is not None:
        assert "FMI 2.0 Co-Simulation and Model Exchange" in page and "no Model Exchange" not in page
        assert f"{md.numberOfContinuousStates} continuous states" in page
        assert f"{md.numberOfEventIndicators} event indicators" in page
    else:
        assert "no Model Exchange" in page and "Co-Simulation and Model Exchange" not in page
    once = md.coSimulation.canBeInstantiatedOnlyOncePerProcess
    assert ("one instance per process" if once else "several instances per process") in page
