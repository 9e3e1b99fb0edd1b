"""Builds the `mamm` extension module with CMake for `pip install .` (see pyproject.toml).

The module is the CMake target mamm_python (python/CMakeLists.txt); only it and the static
libraries it links are built (no tests, benchmarks or apps), in build/pip/ of this source tree
(MAMM_PIP_BUILD_DIR overrides it), for the Python that runs pip. Extra CMake arguments come from
the environment variable CMAKE_ARGS (e.g. "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"), parallel jobs
from CMAKE_BUILD_PARALLEL_LEVEL (default: the CPU count). Needs cmake, a C++20 compiler, Eigen 3.4,
nlohmann-json, pybind11-dev and python3-dev; nothing is downloaded.
"""

import os
import pathlib
import re
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


def project_version():
    """The version of CMakeLists.txt's project() call, so the two never disagree."""
    text = (ROOT / "CMakeLists.txt").read_text()
    match = re.search(r"project\(mamm\s+VERSION\s+([0-9.]+)", text)
    if not match:
        raise RuntimeError("CMakeLists.txt: no 'project(mamm VERSION x.y.z' line")
    return match.group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = pathlib.Path(os.environ.get("MAMM_PIP_BUILD_DIR", ROOT / "build" / "pip"))
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(build),
            "-DCMAKE_BUILD_TYPE=Release",
            "-DMAMM_BUILD_TESTS=OFF", "-DMAMM_BUILD_BENCH=OFF", "-DMAMM_BUILD_PYTHON=ON",
            f"-DPython3_EXECUTABLE={sys.executable}", "-DPYBIND11_FINDPYTHON=ON",
        ]
        if shutil.which("ninja"):
            configure += ["-G", "Ninja"]
        configure += shlex.split(os.environ.get("CMAKE_ARGS", ""))
        subprocess.check_call(configure)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.check_call(["cmake", "--build", str(build), "--target", "mamm_python",
                               "--parallel", jobs])
        built = sorted((build / "python").glob("mamm.*.so"))
        if len(built) != 1:
            raise RuntimeError(f"expected one mamm.*.so in {build / 'python'}, found {built}")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    version=project_version(),
    ext_modules=[Extension("mamm", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
