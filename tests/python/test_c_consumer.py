"""The installed C API as a C-only user meets it: `cmake --install` of the C++ tree (build/cpp,
``make cpp``) into a prefix, then tests/consumer/consumer.c built against that prefix alone,
without Eigen (the C++ core's dependency, which the C API keeps inside its library), once
through the CMake package (clutchctl::capi) and once through pkg-config (clutchctl.pc)."""
import os
import pathlib
import shutil
import subprocess

import pytest

import clutchctl as cc

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = ROOT / "build" / "cpp"
CONSUMER_C = ROOT / "tests" / "consumer" / "consumer.c"
# A machine without Eigen: whatever the CMAKE_PREFIX_PATH, find_package(Eigen3) finds nothing.
NO_EIGEN = "-DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=TRUE"


def _run(*argv, **kw):
    return subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=300, **kw)


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    if not (BUILD / "cmake_install.cmake").is_file():
        pytest.fail(f"{BUILD} is not configured: build the C++ tree first (make cpp)", pytrace=False)
    out = tmp_path_factory.mktemp("c-consumer") / "prefix"
    for component in ("runtime", "devel"):
        r = _run("cmake", "--install", BUILD, "--prefix", out, "--component", component)
        assert r.returncode == 0, r.stderr
    return out


def _c_project(tmp_path, components=""):
    src = tmp_path / "src"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.18)\n"
        "project(c_only LANGUAGES C)\n"
        f"find_package(clutchctl 0.1 REQUIRED CONFIG {components})\n"
        f"add_executable(consumer_c {CONSUMER_C.as_posix()})\n"
        "set_target_properties(consumer_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)\n"
        "target_compile_options(consumer_c PRIVATE -Wall -Wextra -pedantic -Werror)\n"
        "target_link_libraries(consumer_c PRIVATE clutchctl::capi m)\n")
    return src


def test_a_c_only_cmake_project_without_eigen_uses_the_c_api(prefix, tmp_path):
    # The package called find_dependency(Eigen3) unconditionally: this failed to configure.
    src, build = _c_project(tmp_path), tmp_path / "build"
    r = _run("cmake", "-S", src, "-B", build, f"-DCMAKE_PREFIX_PATH={prefix}", NO_EIGEN)
    assert r.returncode == 0, r.stdout + r.stderr
    r = _run("cmake", "--build", build)
    assert r.returncode == 0, r.stdout + r.stderr
    r = _run(build / "consumer_c")
    assert r.returncode == 0, r.stdout + r.stderr


def test_asking_for_the_cpp_core_without_eigen_says_what_is_missing(prefix, tmp_path):
    src = _c_project(tmp_path, "COMPONENTS core capi")
    r = _run("cmake", "-S", src, "-B", tmp_path / "build", f"-DCMAKE_PREFIX_PATH={prefix}", NO_EIGEN)
    assert r.returncode != 0 and "Eigen3" in r.stderr, r.stderr


@pytest.mark.skipif(shutil.which("pkg-config") is None, reason="needs pkg-config")
def test_pkg_config_builds_a_c_program_on_the_installed_c_api(prefix, tmp_path):
    env = {**os.environ, "PKG_CONFIG_PATH": str(prefix / "lib" / "pkgconfig")}
    r = _run("pkg-config", "--modversion", "clutchctl", env=env)
    assert (r.returncode, r.stdout.strip()) == (0, cc.__version__), r.stderr
    flags = _run("pkg-config", "--cflags", "--libs", "clutchctl", env=env)
    assert flags.returncode == 0, flags.stderr
    libdir = _run("pkg-config", "--variable=libdir", "clutchctl", env=env).stdout.strip()
    assert pathlib.Path(libdir).resolve() == (prefix / "lib").resolve()
    exe = tmp_path / "consumer_c"
    r = _run("cc", "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", CONSUMER_C, "-o", exe,
             *flags.stdout.split(), f"-Wl,-rpath,{libdir}", "-lm")
    assert r.returncode == 0, r.stderr
    r = _run(exe)
    assert r.returncode == 0, r.stdout + r.stderr
