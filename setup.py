"""Build of gjmctl's one compiled module, ``gjmctl._rk4`` (the held-torque plant's RK4 loop).

Everything else about the package is in ``pyproject.toml``. The module is
compiled against the Pinocchio, Eigen and Boost headers that the ``pin`` and
``cmeel-eigen`` wheels of the build environment ship in their ``cmeel.prefix``
(see ``[build-system] requires``); it links only Boost.Serialization, which
``import pinocchio`` has already loaded when ``gjmctl.plant`` imports it.
"""

from pathlib import Path

import cmeel
from cmeel.consts import CMEEL_PREFIX
from pybind11.setup_helpers import Pybind11Extension
from setuptools import setup

PREFIX = Path(cmeel.__file__).resolve().parent.parent / CMEEL_PREFIX

# Pinocchio's joint variant has more alternatives than Boost.MPL's default
# limits: the same definitions as Pinocchio's exported CMake target.
PINOCCHIO_DEFINITIONS = [
    ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
    ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
    ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
    ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
]

setup(
    ext_modules=[
        Pybind11Extension(
            "gjmctl._rk4",
            ["native/rk4.cpp"],
            include_dirs=[str(PREFIX / "include"), str(PREFIX / "include" / "eigen3")],
            library_dirs=[str(PREFIX / "lib")],
            libraries=["boost_serialization"],
            # Installed (not editable), the library sits in site-packages/cmeel.prefix/lib.
            runtime_library_dirs=["$ORIGIN/../cmeel.prefix/lib"],
            define_macros=PINOCCHIO_DEFINITIONS,
            # No debug info (halves the build); the deprecations are inside Pinocchio's headers.
            extra_compile_args=["-O2", "-g0", "-Wno-deprecated-declarations"],
            cxx_std=17,
        )
    ]
)
