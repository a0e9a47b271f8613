"""Command-line interface: parse, call the library, print or write files."""
