"""Design T and the gains from the sampled damping margin, write the suggestion, run it.

Run: python examples/design_then_run.py   (writes designed.toml in the working folder)
"""

import gjmctl
from gjmctl.design import checked_suggestion, design_scenario, write_scenario

result = design_scenario("sixdof_fast_wrist", margin=0.8)  # μ ≤ 1.6 along the motion
suggestion = checked_suggestion(result, change="gains")  # its run: torques within the limits
print("gains ×", suggestion.scale, "bound by", suggestion.bound)
write_scenario(suggestion.scenario, "designed.toml")
record = gjmctl.run_scenario("designed.toml", simulation__duration=2.0)
print(gjmctl.summarize(record))
