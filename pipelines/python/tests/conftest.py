"""pytest options of the volmesh Python tests: the command (to compare with) and the bundled images."""
import pathlib

import pytest


def pytest_addoption(parser):
    parser.addoption("--volmesh", required=True, help="the volmesh command built beside the module")
    parser.addoption("--testdata", required=True, help="the project's testdata folder")


@pytest.fixture(scope="session")
def volmesh_command(request):
    return request.config.getoption("--volmesh")


@pytest.fixture(scope="session")
def testdata(request):
    return pathlib.Path(request.config.getoption("--testdata"))
