import cropdust, matplotlib.pyplot as plt
s = cropdust.Scenario()                          # the built-in seed scenario
design = cropdust.optimize(s, generations=30, parcel_budget=500)["best"]   # a short GA run
land, t, out = cropdust.landings(s, design), s.targets(), cropdust.evaluate(s, design)
hit, x, y = land["hit"], land["landing_x_m"], land["landing_y_m"]
plt.scatter(t["x_m"], t["y_m"], s=6, c="lightgray", label="targets")
plt.scatter(x[~hit], y[~hit], s=1, c="tab:red", label="missed")
plt.scatter(x[hit], y[hit], s=1, c="tab:green", label="on target")
plt.gca().set_aspect("equal"); plt.legend(); plt.xlabel("x, m"); plt.ylabel("y, m")
plt.title(f"Pi = {out['pi']:.4f}, volume on target {out['fraction_on_target']:.1%}"); plt.savefig("landing_map.png", dpi=120)
