"""Words for the "About the model" modal and the legends (markdown with unicode maths; no LaTeX in viser)."""

ABOUT_MARKDOWN = """
### What you are looking at
A freight wagon (half vehicle: car body, two bogies, four wheels) runs at speed **V** along a
90 m rail on discrete supports. One wheel may carry a **flat**: every turn, the wheel drops
into the rail and hits it. The solver integrates the coupled equations in time; the page
replays the solved history.

### The parts
- **Vehicle, 10 degrees of freedom** q = [y_c, θ_c, y_b1, θ_b1, y_b2, θ_b2, y_w1 … y_w4]:
  car body and bogies bounce (y) and pitch (θ, front up positive); wheels only bounce.
  Secondary springs K_s2, C_s2 join car and bogies, primary springs K_s1, C_s1 bogies and wheels.
- **Rail**: an Euler–Bernoulli beam written as y_r(x, t) = φ(x)ᵀ z(t) with 2 + 2k global
  functions φ = [1, f(x), sin κₙx, cos κₙx], κₙ = 2πn/l. The control **k** sets how fine the
  rail can bend: the shortest wavelength is l/k (0.3 m at k = 300, half the sleeper spacing).
- **Track**, one set per sleeper (N = 150, every 0.6 m): rail pad K_p, C_p → half sleeper M_s →
  ballast K_b, C_b → ballast block M_bl → subgrade K_sg, C_sg → ground; neighbouring blocks are
  tied by shear springs K_sh, C_sh.
- **Contact**: *Model 1* puts a spring K_w = 5 K_s1 between wheel and rail, P = K_w·δ with
  δ = y_r(x_w) + r − y_w. It also works in tension, so **P < 0 means the wheel would lift
  off** (red arrows). *Model 2* makes the contact rigid, y_w = y_r(x_w) + r, and P is the
  constraint force.
- **Wheel flat** of depth d on radius R: chord L_f = 2√(2Rd − d²), rounded profile
  d(s) = (d/2)(1 − cos 2πs/L_f), once per wheel turn (2πR of rolling).
- **Roughness**: a random rail profile drawn from a published spectrum (FRA class 1–6,
  ISO 3095) with a seed, so a run is reproducible.

### The controls
- **Speed** V [km/h]; **flat depth** d [mm] and which wheel carries it (1 leads).
- **Foundation stiffness ×** scales K_b and K_sg together (soft or stiff ground); the
  Advanced folder scales pad, ballast, subgrade and shear stiffness one by one
  (ballast and subgrade multiply with the foundation factor).
- **Preset**: *paper* is Table 1 with k = 10; *converged* is the same track with k = 300.
- **Model**: 1, 2, or both (both solves twice and compares them in the charts).

### The picture
Every vertical displacement is drawn × the **exaggeration** factor (the label in the scene).
Sleepers and the rail head are coloured by deflection (legend in the View tab). The vehicle
is drawn relative to its static position on the rail (the suspension's static sag would
otherwise be × 200 too). Arrows show the force each wheel puts on the rail: 1 m ≙ 100 kN.
"""

BASIS_MARKDOWN = (
    "The rail's shape is a sum of these functions: y_r(x, t) = Σ φᵢ(x)·zᵢ(t). "
    "1 is a rigid lift, f(x) a rigid tilt made orthogonal to the waves, then sin κₙx and cos κₙx."
)
