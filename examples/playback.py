"""A run as a self-contained meshcat page (open it in any browser, no server needed).

Run: python examples/playback.py   (writes basic.html in the working folder)
"""

import gjmctl

record = gjmctl.run_scenario("sixdof_basic", simulation__duration=5.0)
page = gjmctl.export_html(record, "basic.html")
print("open", page)
