"""The console's screens: main, survey, help, confirmation."""
