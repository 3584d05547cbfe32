"""Files: sessions, data tables and mesh formats; pure Python, never imports Qt."""
