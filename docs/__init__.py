"""The documents the notes and messages point to (shipped inside the package as
twosphere_cli.docs: ``twosphere docs NAME`` prints one from any directory)."""
