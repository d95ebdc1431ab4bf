"""What every block shares: one-line errors and warnings (:mod:`.errors`), Drake's log
messages (:mod:`.drake_logging`), YAML reading (:mod:`.yaml_files`), what differs between
Drake releases (:mod:`.drake_version`), the compiled dense numerics under every kernel
(:mod:`.numerics`) and their on-disk cache (:mod:`.kernel_cache`), and the console's
progress lines (:mod:`.console`).

Nothing here imports another block of the package.
"""
