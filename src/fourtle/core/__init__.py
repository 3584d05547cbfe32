"""fourtle.core: the mathematics, pure Python and numpy; never imports Qt."""
