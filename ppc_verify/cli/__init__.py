"""The `ppc-verify` command line: parses arguments and configuration, calls the core, prints, exits
(docs/cli.md). It never computes a result itself."""
