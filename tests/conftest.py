import os
import sys

# Qt renders offscreen in every test run (no screen on CI machines)
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "core"))
