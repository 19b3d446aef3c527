"""The studies shipped with codesign: this folder is the package ``codesign.studies_data``.

Its ``*.toml`` files are package data (``pyproject.toml`` maps the package to this
folder), so a wheel carries them; ``codesign studies`` lists them and ``codesign init
NAME`` copies one (:mod:`codesign.app.studies`).
"""
