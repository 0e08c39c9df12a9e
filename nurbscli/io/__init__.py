"""The I/O shell: files and formats. The numerical core never imports this."""
