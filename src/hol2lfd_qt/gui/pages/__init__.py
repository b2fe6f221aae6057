"""The main window's pages, one module each, in workflow order."""
