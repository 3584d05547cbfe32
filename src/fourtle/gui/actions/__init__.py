"""What installs the window's menus, shortcuts and context menus: export, sessions, atlas."""
