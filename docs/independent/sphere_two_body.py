#!/usr/bin/env python3
"""Second derivation (independent of rollgen's Rust code) of the TWO-BODY pendulum-driven spherical
robot: model-specs/sphere_two_body.toml and model-specs/sphere_two_body_servo.toml, compared in
docs/sphere-models.md with the lumped model of seed 001 (model-specs/sphere_robot.toml).

Bodies (first principles):
  shell     mass m - M, isotropic inertia J - M l^2 about its centre c = (x, y, r), orientation
            R_S = R_Z(psi) R_X(u) R_Y(v); rolls without slipping: c' + omega_S x (-r e_Z) = 0.
  pendulum  point mass M at p = c + R_Z(psi) R_X(u) R_Y(phi) R_X(-theta) (0, 0, -l): the hub
            turns by phi about the shaft j (DC motor, torque tau_v between shell and hub), the
            servo tilts the arm by theta relative to the shaft (torque tau_theta).
  T = (m - M)|c'|^2/2 + (J - M l^2)|omega_S|^2/2 + M|p'|^2/2,  V = M g p_z,
  generalized forces: v: tau_v - k_f r vd,  phi: -tau_v,  theta: tau_theta.
Lagrange's equations in (x, y, psi, u, v, phi, theta); the two rolling multipliers are eliminated
by projecting onto the independent coordinates (E_i + (dxd/dqd_i) E_x + (dyd/dqd_i) E_y = 0),
then xd, yd, xdd, ydd are replaced by the constraint. The implicit equations E(q, qd, qdd) = 0
are linearised at straight rolling u = psid = 0, vd = Omega0, phi = theta = 0, qdd = 0,
tau_v = k_f r Omega0 (the hub's reaction tau_v is unbalanced at phi = 0, as the spec declares;
the exact equilibrium sin(phi0) = tau_v/(M g l) is also analysed at the end).

Run:  python3 docs/independent/sphere_two_body.py     (SymPy only; deterministic; < 1 min)
"""
import sympy as sp

R_ = sp.Rational


def fmt(x, n=4):
    z = complex(sp.N(x, 30))
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:+.{n}f}"
    return f"{z.real:+.{n}f} {z.imag:+.{n}f}j"


def roots_of(poly_expr, var, n=4):
    rts = sp.Poly(sp.expand(poly_expr), var).nroots(n=30, maxsteps=200)
    rts = sorted(rts, key=lambda z: (round(float(sp.re(z)), 9), float(sp.im(z))))
    return ", ".join(fmt(z, n) for z in rts)


def same(a, b):
    return "same" if sp.simplify(a - b) == 0 else "DIFFERENT"


def Rx(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])


def Ry(a):
    return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])


def Rz(a):
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


m, r, J, M, l, g, k_f, W = sp.symbols('m r J M l g k_f Omega0', positive=True)
tau_v, tau_th = sp.symbols('tau_v tau_theta')
P = {m: R_('5.089'), r: R_('0.226'), J: R_('0.11457'), M: R_('1.795'), l: R_('0.065'),
     g: R_('9.81'), k_f: R_('0.57'), W: R_('0.6283185307')}

names = ['x', 'y', 'psi', 'u', 'v', 'phi', 'theta']
q = sp.symbols(' '.join(names))
qd = sp.symbols(' '.join(n + 'd' for n in names))
qdd = sp.symbols(' '.join(n + 'dd' for n in names))
x, y, psi, u, v, phi, th = q
xd, yd, psid, ud, vd, phid, thd = qd
xdd, ydd, psidd, udd, vdd, phidd, thdd = qdd


def ddt(e):
    return sum(sp.diff(e, a) * b for a, b in zip(list(q) + list(qd), list(qd) + list(qdd)))


print("Two-body spherical robot (model-specs/sphere_two_body.toml, _servo.toml): independent SymPy derivation")
print("=" * 78)
print("parameters: " + ", ".join(f"{k}={float(val):g}" for k, val in P.items()))

# ----------------------------------------------------------------------------- kinematics
RL = Rz(psi) * Rx(u)
RS = RL * Ry(v)
RP = RL * Ry(phi) * Rx(-th)
Om = (RS.applyfunc(ddt) * RS.T).applyfunc(sp.simplify)
wS = sp.Matrix([Om[2, 1], Om[0, 2], Om[1, 0]])
c = sp.Matrix([x, y, r])
p = c + RP * sp.Matrix([0, 0, -l])
roll = (c.applyfunc(ddt) + wS.cross(sp.Matrix([0, 0, -r]))).applyfunc(sp.simplify)
sol = sp.solve([roll[0], roll[1]], [xd, yd], dict=True)[0]
sol = {k_: sp.simplify(val) for k_, val in sol.items()}
print("\n-- rolling constraint of the shell --")
print(" xd =", sp.sstr(sp.collect(sp.expand(sol[xd]), [ud, vd])), "   yd =",
      sp.sstr(sp.collect(sp.expand(sol[yd]), [ud, vd])))
print(" pendulum position p =", [sp.sstr(sp.simplify(e)) for e in p])

cd = c.applyfunc(ddt)
pd = p.applyfunc(ddt)
T = (R_(1, 2) * (m - M) * (cd.T * cd)[0] + R_(1, 2) * (J - M * l**2) * (wS.T * wS)[0]
     + R_(1, 2) * M * (pd.T * pd)[0])
V = M * g * p[2]
Lg = T - V
Q = {x: 0, y: 0, psi: 0, u: 0, v: tau_v - k_f * r * vd, phi: -tau_v, th: tau_th}
Eq = {a: ddt(sp.diff(Lg, ad)) - sp.diff(Lg, a) - Q[a] for a, ad in zip(q, qd)}
ind = [psi, u, v, phi, th]
indd = [psid, ud, vd, phid, thd]
inddd = [psidd, udd, vdd, phidd, thdd]
sub_d = {xd: sol[xd], yd: sol[yd]}
sub_dd = {xdd: ddt(sol[xd]), ydd: ddt(sol[yd])}
red = []
for a, ad in zip(ind, indd):
    e = Eq[a] + sp.diff(sol[xd], ad) * Eq[x] + sp.diff(sol[yd], ad) * Eq[y]
    red.append(e.subs(sub_dd).subs(sub_d))

# ----------------------------------------------------------------------------- linearisation
op = {a: 0 for a in list(q) + list(qd) + list(qdd)}
op[vd] = W
op_in = {tau_v: k_f * r * W, tau_th: 0}
opall = dict(op)
opall.update(op_in)
print("\n-- residuals at the operating point (rows psi, u, v, phi, theta) --")
print(" ", [sp.simplify(e.subs(opall)) for e in red],
      "  (phi row: the drive reaction -tau_v on the hub, unbalanced at phi = 0)")
for a in (x, y, psi, v):
    assert all(sp.simplify(sp.diff(e, a)) == 0 for e in red), a
print(" the reduced equations do not depend on x, y, psi, v (cyclic)")


def jac(vars_):
    return sp.Matrix([[sp.simplify(sp.diff(e, z).subs(opall)) for z in vars_] for e in red])


Mm, Cm, Km = jac(inddd), jac(indd), jac(ind)
Bm = -jac([tau_v, tau_th])
print("\n-- linearised  M dq'' + C dq' + K dq = B [tau_v, tau_theta],  q = (psi, u, v, phi, theta) --")
for nm, A_ in (("M", Mm), ("C", Cm), ("K", Km), ("B", Bm)):
    print(f" {nm} =")
    for i in range(A_.shape[0]):
        print("    ", [sp.sstr(sp.factor(e)) for e in A_.row(i)])
lat, lon = [0, 1, 4], [2, 3]
cross = [A_[i, j] for A_ in (Mm, Cm, Km) for i in lat for j in lon] + \
        [A_[i, j] for A_ in (Mm, Cm, Km) for i in lon for j in lat]
print(" lateral (psi, u, theta) / longitudinal (v, phi) cross terms all zero:", all(e == 0 for e in cross))

s = sp.Symbol('s')
Dfull = (Mm * s**2 + Cm * s + Km)
I_ = J + m * r**2 - 2 * M * l * r
A_c = J + m * r**2 - M * l**2 - M * l * r
print("\n-- lateral equations (closed forms of docs/sphere-models.md), I = J + m r^2 - 2 M l r,"
      " A = J + m r^2 - M l^2 - M l r --")
pd_, ud_, thd_ = sp.symbols('psidd ud thetadd')
Xl = [psi, u, th]
rowsl = []
for i in lat:
    e = sum(Mm[i, j] * inddd[j] + Cm[i, j] * indd[j] + Km[i, j] * ind[j] for j in lat) - Bm[i, 1] * tau_th
    rowsl.append(sp.expand(e))
claims = [(J - M * l**2) * (psidd + W * ud),
          I_ * udd + M * l * (r - l) * thdd - W * A_c * psid + M * g * l * (u - th),
          M * l * (r - l) * udd + M * l**2 * thdd - M * l * r * W * psid + M * g * l * (th - u) - tau_th]
for nm, e, cl in zip(("psi", "u", "theta"), rowsl, claims):
    print(f" {nm:5} row: {sp.sstr(sp.collect(e, [psidd, udd, thdd, psid, ud, u, th], sp.factor))} = 0")
    print(f"        vs docs closed form: {same(e, cl)}")

# free pendulum (input tau_theta), state [u, ud, psid, theta, thetad]
Ml = Mm.extract(lat, lat)
Cl = Cm.extract(lat, lat)
Kl = Km.extract(lat, lat)
pfree = sp.factor(sp.cancel((Ml * s**2 + Cl * s + Kl).det() / s))   # psi -> psid removes one s
wp2 = g * (J + m * r**2 - M * l**2) / (l * (J + (m - M) * r**2 - M * l**2))
print("\n-- lateral, pendulum free (input tau_theta), state [u, ud, psid, theta, thetad] --")
print(" det(M s^2 + C s + K)/s =", sp.sstr(pfree))
lc = sp.Poly(pfree, s).LC()
print(" = LC * s (s^2 + Omega0^2)(s^2 + w_p^2) with w_p^2 = g (J + m r^2 - M l^2)/(l (J + (m-M) r^2 - M l^2)):",
      same(pfree, lc * s * (s**2 + W**2) * (s**2 + wp2)))
print(" poles:", roots_of(pfree.subs(P), s), "  w_p =", fmt(sp.sqrt(wp2.subs(P))), "rad/s")
print(" root at s = j Omega0 for all parameters:", sp.simplify(pfree.subs(s, sp.I * W)) == 0)
# transfer functions from tau_theta
adj = (Ml * s**2 + Cl * s + Kl)
Bl = Bm.extract(lat, [1])
Hfree = sp.factor(sp.simplify((adj.LUsolve(Bl))[1]))
print(" u/tau_theta =", sp.sstr(Hfree))
znum = sp.numer(sp.together(Hfree))
print("   zeros:", roots_of(znum.subs(P), s) if sp.degree(znum, s) > 0 else "none")

# servo held (sphere_two_body_servo.toml): theta prescribed, rows psi, u
print("\n-- lateral, tilt held by the servo (theta = input, w_theta = thetad), state [u, ud, psid, theta] --")
rows2, cols2 = [0, 1], [0, 1]
Ds = Dfull.extract(rows2, cols2)
bth = -Dfull.extract(rows2, [4])
Hs = sp.factor(sp.simplify((Ds.LUsolve(bth))[1]))
Hclaim = M * l * (g - (r - l) * s**2) / (I_ * s**2 + M * g * l + W**2 * A_c)
print(" u/theta =", sp.sstr(Hs))
print("   vs docs: M l (g - (r - l) s^2)/(I s^2 + M g l + Omega0^2 A):", same(Hs, Hclaim))
print("   zeros +/- sqrt(g/(r - l)) =", fmt(sp.sqrt((g / (r - l)).subs(P))), "rad/s; numeric zeros:",
      roots_of(sp.numer(sp.together(Hs)).subs(P), s))
# explicit A of the 4-state model (w = dw/dt = 0 part): theta' = w, [psidd, udd] from rows psi, u
Ms_ = Mm.extract(rows2, cols2)
rhs = -(Cm.extract(rows2, [0, 1]) * sp.Matrix([psid, ud]) + Km.extract(rows2, [1]) * u
        + Km.extract(rows2, [4]) * th)
accs = Ms_.LUsolve(rhs)
xs = [u, ud, psid, th]
fs = [ud, accs[1], accs[0], 0]
As = sp.Matrix([[sp.diff(fi, z) for z in xs] for fi in fs])
print(" A =", [[sp.sstr(sp.factor(e)) for e in As.row(i)] for i in range(4)])
ch = sp.factor((s * sp.eye(4) - As).det())
w2 = (M * g * l + W**2 * A_c) / I_
print(" det(sI - A) =", sp.sstr(ch), " ; = s^2 (s^2 + w^2), w^2 = (M g l + Omega0^2 A)/I:",
      same(ch, s**2 * (s**2 + w2)))
print(" poles:", roots_of(ch.subs(P), s), "  w =", fmt(sp.sqrt(w2.subs(P))), "rad/s, period",
      fmt(2 * sp.pi / sp.sqrt(w2.subs(P))), "s")
dc2 = Hs.subs(s, 0)
dcl = M * g * l / ((m * r**2 + J) * W**2)
print(" DC gain u/theta: two-body M g l/(M g l + Omega0^2 A) =", fmt(dc2.subs(P)),
      "   lumped M g l/((m r^2 + J) Omega0^2) =", fmt(dcl.subs(P)), "  ratio", fmt((dcl / dc2).subs(P), 2))
print(" stiffness M g l =", fmt((M * g * l).subs(P)), "N m   vs Omega0^2 (J + m r^2) =",
      fmt((W**2 * (J + m * r**2)).subs(P)), "N m")

# longitudinal, state [v, vd, phi, phid], input tau_v
print("\n-- longitudinal (input tau_v), state [v, vd, phi, phid] --")
Dlon = Dfull.extract(lon, lon)
plon = sp.factor((Dlon).det())
print(" det(M s^2 + C s + K) =", sp.sstr(plon))
print(" poles:", roots_of(plon.subs(P), s), "   lumped pole -k_f r/(m r^2 + J) =",
      fmt((-k_f * r / (m * r**2 + J)).subs(P)))
blon = Bm.extract(lon, [0])
solv = Dlon.LUsolve(blon)
Hv = sp.factor(sp.simplify(s * solv[0]))
Hphi = sp.factor(sp.simplify(solv[1]))
print(" vd/tau_v =", sp.sstr(Hv))
print("   zeros:", roots_of(sp.numer(sp.together(Hv)).subs(P), s), "  (+/- sqrt(g/(r - l)):",
      same(sp.factor(sp.numer(sp.together(Hv))).subs(s, sp.sqrt(g / (r - l))), 0) + " root)")
print("   DC gain vd/tau_v =", fmt(Hv.subs(s, 0).subs(P)), "(rad/s)/(N m); lumped 1/(k_f r) =",
      fmt((1 / (k_f * r)).subs(P)))
print(" phi/tau_v =", sp.sstr(Hphi), "  DC gain", fmt(Hphi.subs(s, 0).subs(P)), "rad/(N m)")
tv0 = (k_f * r * W).subs(P)
print(" steady hub angle: sin(phi0) = k_f r Omega0/(M g l) =", fmt(tv0 / (M * g * l).subs(P)),
      " phi0 =", fmt(sp.asin(tv0 / (M * g * l).subs(P)) * 180 / sp.pi, 3), "deg")

# ----------------------------------------------------------------------------- exact equilibrium
print("\n-- cross-check: linearisation at the exact equilibrium phi = phi0 (numerical) --")
Pn = {k_: sp.Float(val, 30) for k_, val in P.items()}
res_phi = red[3].subs({a: val for a, val in opall.items() if a != phi}).subs(Pn)
phi0 = sp.nsolve(res_phi, phi, 0.07, prec=30)
print(" phi row residual = 0 at phi0 =", fmt(phi0, 6), "rad =", fmt(phi0 * 180 / sp.pi, 3), "deg")
op2 = {a: val for a, val in opall.items()}
op2[phi] = phi0


def jac2(vars_):
    return sp.Matrix([[sp.N(sp.diff(e, z).subs(op2).subs(Pn), 30) for z in vars_] for e in red])


print(" residuals:", [fmt(sp.N(e.subs(op2).subs(Pn), 30), 3) for e in red])
M2, C2, K2 = jac2(inddd), jac2(indd), jac2(ind)
D2 = M2 * s**2 + C2 * s + K2
cross2 = max(abs(complex(A_[i, j])) for A_ in (M2, C2, K2) for i in lat for j in lon)
print(" largest lateral/longitudinal cross term:", f"{cross2:.1e}")
def strip_s(detexpr):
    """Divide a numerical characteristic polynomial by s (psi is cyclic: its K column is 0)."""
    cs = sp.Poly(sp.expand(detexpr), s).all_coeffs()
    assert abs(complex(cs[-1])) < 1e-20 * max(abs(complex(cc)) for cc in cs), cs[-1]
    return sum(cc * s**k for k, cc in enumerate(reversed(cs[:-1])))


print(" longitudinal poles at phi0 [v, vd, phi, phid]:", roots_of(sp.expand(D2.extract(lon, lon).det()), s))
print(" lateral free poles at phi0 [u, ud, psid, theta, thetad]:", roots_of(strip_s(D2.extract(lat, lat).det()), s))
print(" lateral servo poles at phi0 [u, ud, psid, theta]: +0.0000 (theta integrator),",
      roots_of(strip_s(D2.extract([0, 1], [0, 1]).det()), s))
print(" (not a rollgen claim: the spec linearises at phi = 0; at phi0 the vertical-spin pole leaves 0 and the")
print("  oscillatory pairs get real parts of order 1e-3 1/s)")
