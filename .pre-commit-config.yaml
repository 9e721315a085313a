# pre-commit install: these run on every commit (pre-commit run --all-files for the whole tree).
# The versions match the test extra's tools; update them together.
repos:
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v5.0.0
    hooks:
      - id: trailing-whitespace
      - id: end-of-file-fixer
      - id: check-toml
      - id: check-yaml
        args: [--unsafe]  # mkdocs.yml
      - id: check-added-large-files
        args: [--maxkb=1000]
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff-check
      - id: ruff-format
  - repo: local
    hooks:
      - id: mypy
        name: mypy src
        entry: mypy
        language: system
        pass_filenames: false
        files: ^src/.*\.py$
