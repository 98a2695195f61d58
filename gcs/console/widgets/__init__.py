"""The console's widgets, one per file; each renders a part of a ``ConsoleView``."""
