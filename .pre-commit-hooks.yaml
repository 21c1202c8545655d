# pre-commit hook: fail a commit when a fleet file no longer holds formation.
# In your .pre-commit-config.yaml:
#   - repo: <this repository>
#     rev: v0.2.0
#     hooks:
#       - id: auvform-certify
#         files: ^fleets/        # which YAML files are fleet files (override as needed)
- id: auvform-certify
  name: auvform certify
  description: Certify leader-follower AUV fleet files (exit 1 when a file is not certified).
  entry: auvform certify
  language: python
  types: [yaml]
  files: (^|/)(configs|fleets?)/
  require_serial: true
