"""The package list only; everything else is in pyproject.toml.

Every ``wpg_*`` package under ``src/`` (found, so a new subpackage needs no edit here) plus
``wpg_params``, which is ``params/`` shipped as package data (``pyproject.toml``'s
``package-dir`` maps it). ``[tool.setuptools.packages.find]`` cannot add a package that lives
outside its ``where``.
"""

from setuptools import find_namespace_packages, find_packages, setup

setup(
    packages=[
        *find_packages("src", include=["wpg_*"]),
        "wpg_params",
        *(f"wpg_params.{sub}" for sub in find_namespace_packages("params")),
    ]
)
