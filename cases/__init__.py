"""The case files of twosphere reproduce (shipped inside the package as twosphere_cli.paper_cases)."""
