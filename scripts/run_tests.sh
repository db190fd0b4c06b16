#!/usr/bin/env bash
# Installs everything (Debian packages, the vgc package with its test, Dask and plot extras) and runs all
# tests: the C++ tests with ctest, then the Python tests with pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install_deps.sh
python -m pip install --quiet ".[test,dask,plots]"
# The C++ tests build with CMake and Ninja: from PyPI where the machine lacks either.
command -v cmake >/dev/null && command -v ninja >/dev/null || python -m pip install --quiet cmake ninja

cmake -S . -B build/cpp -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build/cpp
ctest --test-dir build/cpp --output-on-failure

# The installed package is imported: the sources live under python/, not on the path.
python -m pytest tests/python "$@"
