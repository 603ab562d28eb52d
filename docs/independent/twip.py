#!/usr/bin/env python3
"""Second derivation (independent of rollgen's Rust code) of the two-wheeled inverted pendulum of
seed 002 ("Variable Structure Control of Two-Wheels Inverted Pendulum Mobile Robot", §2-§3),
spec model-specs/twip.toml, published forms model-specs/published/twip.toml, scenarios
model-specs/scenarios/twip_smc.toml and twip_sfic.toml.

From first principles: kinetic energy (3), potential energy (4), dissipation (5) and the
generalized forces (6)-(7) are written from the geometry of Fig. 1; Lagrange's equations are formed
in the coordinates (phi, theta) (rollgen's rows) and in the paper's (beta, theta), beta = theta -
phi; they are linearised at the upright state, giving (8)-(9) and the state equation (10).
Then the sliding-mode analysis of §3 and a fixed-step RK4 simulation of the NONLINEAR model under
the sliding mode law and under integral state feedback (poles -3..-6, Ackermann).

Run:  python3 docs/independent/twip.py      (SymPy only; deterministic; a few seconds)
"""
import math
import sympy as sp

R_ = sp.Rational


def fmt(x, n=6):
    """Fixed format for a real or complex number."""
    z = complex(sp.N(x, 30))
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:+.{n}f}"
    return f"{z.real:+.{n}f} {z.imag:+.{n}f}j"


def roots_of(poly_expr, var):
    """Numerical roots of a polynomial, sorted (real part, then imaginary part)."""
    rts = sp.Poly(sp.expand(poly_expr), var).nroots(n=30, maxsteps=200)
    return sorted(rts, key=lambda z: (round(float(sp.re(z)), 9), float(sp.im(z))))


# ----------------------------------------------------------------------------- parameters
# Table 1 (values as read in model-specs/twip.toml); exact rationals so that the linear algebra
# is exact until the final numerical root finding.
M_b, M_w, I_b, I_w, I_M, r, l, mu_w, mu_g, tau1, eta, g = sp.symbols(
    'M_b M_w I_b I_w I_M r l mu_w mu_g tau1 eta g', positive=True)
P = {M_b: R_('9.01'), M_w: R_('0.51'), I_b: R_('0.2281'), I_w: R_('0.00051'),
     I_M: R_('0.000032'), r: R_('0.062'), l: R_('0.1113'), mu_w: R_('0.005'),
     mu_g: R_('0.0045'), tau1: R_('0.0235'), eta: R_('39.5'), g: R_('9.81')}

print("TWIP (seed 002, model-specs/twip.toml): independent SymPy derivation")
print("=" * 78)
print("Table 1: " + ", ".join(f"{k}={float(v):g}" for k, v in P.items()))

# ----------------------------------------------------------------------------- kinematics
# coordinates (phi, theta); x = r theta (no slip, integrable), beta = theta - phi.
phi, th, phid, thd, phidd, thdd, u1 = sp.symbols('phi theta phid thetad phidd thetadd u1')
q, qd, qdd = [phi, th], [phid, thd], [phidd, thdd]


def ddt(e):
    return sum(sp.diff(e, a) * b for a, b in zip(q + qd, qd + qdd))


xd = r * thd                                   # axle velocity, s2' = r theta'
s1d = xd + l * sp.cos(phi) * phid              # body mass centre: s1 = x + l sin phi
z1d = -l * sp.sin(phi) * phid                  #                   z1 = r + l cos phi
betad = thd - phid
T = (R_(1, 2) * M_w * xd**2 + R_(1, 2) * M_b * (s1d**2 + z1d**2)
     + R_(1, 2) * I_w * thd**2 + R_(1, 2) * I_b * phid**2
     + R_(1, 2) * I_M * eta**2 * betad**2)      # eq. (3): rotor counted as I_M eta^2 beta'^2 / 2
V = M_w * g * r + M_b * g * (r + l * sp.cos(phi))   # eq. (4) (+ the constant M_b g r, immaterial)
D = R_(1, 2) * (mu_w * betad**2 + mu_g * thd**2)    # eq. (5)
# eqs. (6)-(7): Q_beta = eta tau1 u1, Q_theta = 0; delta beta = delta theta - delta phi
Q = {phi: -eta * tau1 * u1, th: eta * tau1 * u1}

print("\n-- energies (3)-(5) in (phi, theta) --")
print("T =", sp.sstr(sp.collect(sp.expand(sp.trigsimp(T)), [phid**2, thd**2, phid * thd])))
print("V =", sp.sstr(V))
print("D =", sp.sstr(sp.expand(D)))
print("Q_phi =", Q[phi], "  Q_theta =", Q[th], "   (from Q_beta = eta*tau1*u1, Q_theta = 0)")

L = T - V
rows = {}
for a, ad in zip(q, qd):
    rows[a] = sp.expand(sp.trigsimp(ddt(sp.diff(L, ad)) - sp.diff(L, a) + sp.diff(D, ad) - Q[a]))
# paper's coordinates: the beta-equation and the theta-equation at fixed beta
# (dq/dbeta = -dq/dphi, d/dtheta|beta = d/dtheta|phi + d/dphi|theta)
E_beta = -rows[phi]
E_theta_beta = sp.expand(rows[phi] + rows[th])

print("\n-- Lagrange's equations, rows E = d/dt dL/dqd - dL/dq + dD/dqd - Q = 0 --")
for name, e in (("phi row (= -(beta-equation); paper's (8))", rows[phi]),
                ("theta row, coordinates (phi, theta)", rows[th]),
                ("theta-equation at fixed beta (= phi row + theta row; paper's (9))", E_theta_beta)):
    print(f"{name}:")
    print("   ", sp.sstr(sp.collect(e, [phidd, thdd, phid, thd, u1])), "= 0")

# ----------------------------------------------------------------------------- linearisation
op = {phi: 0, phid: 0, thd: 0, phidd: 0, thdd: 0, u1: 0}
X = [phi, phid, thd, phidd, thdd, u1]


def lin(e):
    return {v: sp.simplify(sp.diff(e, v).subs(op)) for v in X}


L8, L9 = lin(rows[phi]), lin(E_theta_beta)
print("\n-- linearised at phi = 0, all rates 0 (eqs. 8-9) --")
for name, c in (("(8)", L8), ("(9)", L9)):
    terms = " + ".join(f"({sp.sstr(sp.factor(c[v]))})*{v}" for v in X if c[v] != 0)
    print(f"{name}  {terms} = 0")

a11, a12, a21, a22 = L8[phidd], L8[thdd], L9[phidd], L9[thdd]
Delta = sp.expand(a11 * a22 - a12 * a21)
print("\n a11 =", a11, "\n a12 =", a12, "   (the matrix after (10) prints a12 = M_b*r*l: drops -eta^2*I_M)",
      "\n a21 =", a21, "\n a22 =", a22, "\n Delta = a11*a22 - a12*a21")
print(" numeric: a11 = %s  a12 = %s  a21 = %s  a22 = %s  Delta = %s" % tuple(
    fmt(v.subs(P)) for v in (a11, a12, a21, a22, Delta)))
print(" residual of (8), (9) at the upright state:",
      sp.simplify(rows[phi].subs(op)), sp.simplify(E_theta_beta.subs(op)))

# state equation (10): x = [phi, phid, thetad], u = u1
Mlin = sp.Matrix([[a11, a12], [a21, a22]])
F = -sp.Matrix([[L8[phi], L8[phid], L8[thd], L8[u1]], [L9[phi], L9[phid], L9[thd], L9[u1]]])
G = sp.simplify(Mlin.inv() * F)               # [phidd; thetadd] = G [phi, phid, thetad, u1]
a = {1: G[0, 0], 2: G[1, 0], 3: G[0, 1], 4: G[1, 1], 5: G[0, 2], 6: G[1, 2]}
b = {1: G[0, 3], 2: G[1, 3]}
A = sp.Matrix([[0, 1, 0], [a[1], a[3], a[5]], [a[2], a[4], a[6]]])
B = sp.Matrix([0, b[1], b[2]])

# the printed coefficients, read as in model-specs/published/twip.toml (a gap = lost minus; a
# leading minus is not visible)
Dd = sp.Symbol('Delta')
printed = {
    'a1': (a22 - a12) * M_b * g * l / Dd, 'a2': (a11 - a21) * M_b * g * l / Dd,
    'a3': mu_w * a22 / Dd, 'a4': mu_w * a21 / Dd,
    'a5': (mu_w * a22 + mu_g * a12) / Dd, 'a6': (mu_w * a21 - mu_g * a11) / Dd,
    'b1': a22 * eta * tau1 / Dd, 'b2': a21 * eta * tau1 / Dd}
derived = {'a1': a[1], 'a2': a[2], 'a3': a[3], 'a4': a[4], 'a5': a[5], 'a6': a[6],
           'b1': b[1], 'b2': b[2]}
print("\n-- state equation (10), x = [phi, phid, thetad], u = u1 (motor current) --")
print(f"{'coef':5} {'derived (Table 1)':>18} {'printed, as read':>18}  derived form (Delta = a11 a22 - a12 a21)")
for k in derived:
    dv = derived[k].subs(P)
    pv = printed[k].subs(Dd, Delta).subs(P)
    same = sp.simplify(derived[k] - printed[k].subs(Dd, Delta)) == 0
    # a readable derived form in terms of a_ij and Delta
    form = sp.sstr(sp.simplify(derived[k] * Delta))
    print(f"{k:5} {fmt(dv):>18} {fmt(pv):>18}  {'same ' if same else 'DIFF '} ({form})/Delta")
print(" with the matrix's a12 = M_b*r*l instead of (8)'s: a1 =",
      fmt(((a22 - M_b * r * l) * M_b * g * l / (a11 * a22 - M_b * r * l * a21)).subs(P)))
An, Bn = A.subs(P), B.subs(P)
s = sp.Symbol('s')
print(" A =", [[fmt(v, 5) for v in An.row(i)] for i in range(3)])
print(" B =", [fmt(v, 5) for v in Bn])
print(" open-loop poles:", ", ".join(fmt(z, 4) for z in roots_of((s * sp.eye(3) - An).det(), s)))

# ----------------------------------------------------------------------------- sliding mode
print("\n-- sliding mode analysis (§3) --")


def sliding(Svec):
    Sv = sp.Matrix([Svec])
    SB = (Sv * Bn)[0]
    Abar = (sp.eye(3) - Bn * Sv / SB) * An
    return SB, Abar


S = [12, R_('4.6'), 1]
SB, Abar = sliding(S)
print(" S = [12, 4.6, 1]:  SB =", fmt(SB))
print(" eig((I - B (SB)^-1 S) A) =", ", ".join(fmt(z, 3) for z in roots_of((s * sp.eye(3) - Abar).det(), s)))
# threshold on the phid weight w: S = [12, w, 1]
w = sp.Symbol('w')
SBw, Abw = sliding([12, w, 1])
charw = sp.Poly(sp.cancel((s * sp.eye(3) - Abw).det()), s)
cw = [sp.factor(sp.cancel(ci)) for ci in charw.all_coeffs()]
print(" S = [12, w, 1]: SB(w) = b2 + w*b1 =", fmt(Bn[2], 6), fmt(Bn[1], 6) + "*w")
print("   det(sI - Abar) = s^3 + p1(w) s^2 + p0(w) s + %s, with" % cw[3])
p1, p0 = cw[1], cw[2]
def show(e):
    n_, d_ = sp.fraction(sp.cancel(e))
    lc = sp.Poly(d_, w).LC()
    return ("(" + sp.sstr(sp.N(sp.expand(n_ / lc), 7)) + ") / ("
            + sp.sstr(sp.N(sp.expand(d_ / lc), 7)) + ")")
print("   p1(w) =", show(p1))
print("   p0(w) =", show(p0))
print("   Hurwitz (p1 > 0 and p0 > 0) <=> w >", fmt(sp.solve(SBw, w)[0], 4),
      "(p0 changes sign only where SB = 0; p1's other root",
      fmt(min(sp.solve(sp.numer(sp.together(p1)), w), key=lambda z: float(z)), 2), "has p0 < 0)")
wstar = sp.solve(SBw, w)[0]
print("   SB = 0 at w* = a21/a22 =", fmt(wstar, 4), " (a21/a22 =", fmt((a21 / a22).subs(P), 4), ")")
for wt in [R_(2), R_(4), R_('4.04'), R_('4.06'), R_('4.6'), R_(10), R_(100)]:
    SBt, Abt = sliding([12, wt, 1])
    rr = roots_of((s * sp.eye(3) - Abt).det(), s)
    st = all(float(sp.re(z)) < 1e-12 for z in rr) and sum(abs(complex(z)) < 1e-9 for z in rr) == 1
    print(f"   w = {float(wt):7.3f}: SB = {fmt(SBt, 4)}, poles " + ", ".join(fmt(z, 3) for z in rr)
          + ("  (stable besides the structural 0)" if st else "  (UNSTABLE)"))
# reduced-order formula (14)-(15): x1 = [phi, phid], x2 = thetad, sigma = S1 x1 + S2 x2
A11, A12 = An[0:2, 0:2], An[0:2, 2]
S1 = sp.Matrix([[12, R_('4.6')]])
print(" paper (14)-(15): eig(A11 - A12 S1), S1 = [12, 4.6] =",
      ", ".join(fmt(z, 3) for z in roots_of((s * sp.eye(2) - (A11 - A12 * S1)).det(), s)),
      "  (assumes B1 = 0; here B1 = [0, b1], b1 =", fmt(Bn[1], 4) + ")")
# the same formula in the regular form z = [phi, b2 phid - b1 thetad, thetad] (input absent from z1, z2)
Tm = sp.Matrix([[1, 0, 0], [0, Bn[2], -Bn[1]], [0, 0, 1]])
Az, Bz = Tm * An * Tm.inv(), Tm * Bn
Sz = sp.Matrix([S]) * Tm.inv()
print("   regular form z = [phi, b2*phid - b1*thetad, thetad]: Bz =", [fmt(v, 4) for v in Bz])
A11z, A12z = Az[0:2, 0:2], Az[0:2, 2]
kz = Sz[0, 0:2] / Sz[0, 2]
print("   eig(A11z - A12z S1z/S2z) =",
      ", ".join(fmt(zz, 3) for zz in roots_of((s * sp.eye(2) - (A11z - A12z * kz)).det(), s)))

# ----------------------------------------------------------------------------- simulation
print("\n-- RK4 simulation of the NONLINEAR model from phi = 0.1 rad at rest, 5 s --")
Mnl = sp.Matrix([[sp.diff(rows[phi], v) for v in qdd], [sp.diff(rows[th], v) for v in qdd]])
rhs = -sp.Matrix([rows[phi], rows[th]]).subs({phidd: 0, thdd: 0})
fM = sp.lambdify((phi,), Mnl.subs(P).tolist(), modules='math')
fR = sp.lambdify((phi, phid, thd, u1), rhs.subs(P).tolist(), modules='math')
Af = [[float(v) for v in An.row(i)] for i in range(3)]
Bf = [float(v) for v in Bn]


def accel(x, u):
    (m11, m12), (m21, m22) = fM(x[0])
    (r1,), (r2,) = fR(x[0], x[1], x[2], u)
    det = m11 * m22 - m12 * m21
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m21 * r1) / det


def u_smc(x, Sv=(12.0, 4.6, 1.0), rho=2.0, eps=0.05):
    sig = sum(Sv[i] * x[i] for i in range(3))
    SAx = sum(Sv[i] * sum(Af[i][j] * x[j] for j in range(3)) for i in range(3))
    SBf = sum(Sv[i] * Bf[i] for i in range(3))
    return -(SAx + rho * max(-1.0, min(1.0, sig / eps))) / SBf


# integral state feedback: augmented state [phi, phid, thetad, z], zdot = thetad
Aa = sp.zeros(4, 4)
Aa[0:3, 0:3] = An
Aa[3, 2] = 1
Ba = sp.Matrix([Bn[0], Bn[1], Bn[2], 0])
Ctrb = sp.Matrix.hstack(Ba, Aa * Ba, Aa**2 * Ba, Aa**3 * Ba)
pdes = sp.expand((s + 3) * (s + 4) * (s + 5) * (s + 6))
pc = sp.Poly(pdes, s).all_coeffs()[::-1]      # [c0, c1, c2, c3, 1]
pA = sum((pc[i] * Aa**i for i in range(5)), sp.zeros(4, 4))
K = sp.Matrix([[0, 0, 0, 1]]) * Ctrb.inv() * pA  # Ackermann
Kf = [float(v) for v in K]
print(" SFIC: Ackermann K for poles -3,-4,-5,-6 on [phi, phid, thetad, z], zdot = thetad:")
print("   K =", [f"{v:+.6f}" for v in Kf])
print("   check eig(Aa - Ba K) =", ", ".join(fmt(zz, 6) for zz in roots_of((s * sp.eye(4) - (Aa - Ba * K)).det(), s)))


def u_sfic(x):
    return -sum(Kf[i] * x[i] for i in range(4))


def simulate(law, n_state, dt, t_end=5.0, t_out=0.0025):
    def f(x):
        u = law(x)
        a1_, a2_ = accel(x, u)
        d = [x[1], a1_, a2_]
        if n_state == 4:
            d.append(x[2])
        return d, u

    x = [0.1, 0.0, 0.0] + ([0.0] if n_state == 4 else [])
    sub = int(round(t_out / dt))
    nout = int(round(t_end / t_out))
    out = [(0.0, x[0], law(x))]
    for k in range(nout):
        for _ in range(sub):
            k1, _u = f(x)
            k2, _u = f([x[i] + 0.5 * dt * k1[i] for i in range(n_state)])
            k3, _u = f([x[i] + 0.5 * dt * k2[i] for i in range(n_state)])
            k4, _u = f([x[i] + dt * k3[i] for i in range(n_state)])
            x = [x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(n_state)]
        out.append(((k + 1) * t_out, x[0], law(x)))
    return out


def metrics(out):
    p0, pend = out[0][1], out[-1][1]
    step = p0 - pend
    over = max((pend - p) * (1 if step > 0 else -1) for _, p, _ in out) / abs(step) * 100
    band = 0.02 * abs(step)
    ts = max((t for t, p, _ in out if abs(p - pend) > band), default=0.0)
    upk = max(abs(u) for _, _, u in out)
    pmin = min(p for _, p, _ in out)
    return pend, over, ts, upk, pmin


for name, law, n in (("(a) SMC, S = [12, 4.6, 1], rho = 2, eps = 0.05", u_smc, 3),
                     ("(b) SFIC, poles -3, -4, -5, -6", u_sfic, 4)):
    res = {}
    for dt in (0.0005, 0.00025):
        res[dt] = metrics(simulate(law, n, dt))
    pend, over, ts, upk, pmin = res[0.00025]
    print(f" {name}  (RK4, dt = 0.25 ms; 2.5 ms output grid)")
    pend_s = f"{pend:+.3e}" if abs(pend) > 1e-12 else "0 (|phi| < 1e-12)"
    print(f"   phi(5 s) = {pend_s} rad, min phi = {pmin:+.6f} rad")
    print(f"   overshoot = {over:.2f} %   2 % settling time = {ts:.4f} s   peak |u1| = {upk:.3f} A")
    d = [abs(res[0.0005][i] - res[0.00025][i]) for i in (1, 2, 3)]
    small = lambda e: "< 1e-8" if e < 1e-8 else f"{e:.1e}"
    print(f"   change vs dt = 0.5 ms: overshoot {small(d[0])} %, settling {small(d[1])} s, peak |u1| {small(d[2])} A")
