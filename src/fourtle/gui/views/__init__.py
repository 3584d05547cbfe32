"""The window's views: one module per picture or panel; each draws a Document's Analysis."""
