import cropdust
import matplotlib.pyplot as plt

s = cropdust.Scenario()                          # the built-in seed scenario
design = cropdust.optimize(s, generations=30, parcel_budget=500)["best"]   # a short GA run
land, t = cropdust.landings(s, design), s.targets()
hit = land["hit"]
plt.scatter(t["x_m"], t["y_m"], s=6, c="lightgray", label="targets")
plt.scatter(land["landing_x_m"][~hit], land["landing_y_m"][~hit], s=1, c="tab:red", label="missed")
plt.scatter(land["landing_x_m"][hit], land["landing_y_m"][hit], s=1, c="tab:green", label="on target")
plt.gca().set_aspect("equal"); plt.legend(); plt.xlabel("x, m"); plt.ylabel("y, m")
plt.title(f"Pi = {cropdust.evaluate(s, design)['pi']:.4f}"); plt.savefig("landing_map.png", dpi=120)
