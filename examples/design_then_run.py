"""Design T and the gains from the sampled damping margin, write the suggestion, run it.

Run: python examples/design_then_run.py   (writes designed.toml in the working folder)
"""

import gjmctl
from gjmctl.design import design_scenario, suggested_scenario, write_scenario

result = design_scenario("sixdof_fast_wrist", margin=0.8)  # μ ≤ 1.6 along the motion
print("suggested:", result.design.suggested, "bound by", result.design.bound)
write_scenario(suggested_scenario(result, change="gains"), "designed.toml")
record = gjmctl.run_scenario("designed.toml", simulation__duration=2.0)
print(gjmctl.summarize(record))
