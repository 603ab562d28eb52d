#!/usr/bin/env python3
"""Second derivation (independent of rollgen's Rust code) of the lumped pendulum-driven spherical
robot of seed 001 (TKK thesis, §3.2.1 eqs. 3.3-3.11 and §4.1 eqs. 4.2-4.21):
spec model-specs/sphere_robot.toml and model-specs/sphere_robot_voltage.toml, published forms
model-specs/published/sphere_robot.toml and model-specs/published/sphere_robot_voltage.toml.

From first principles: one rigid sphere (mass m, isotropic inertia J about its centre, radius r)
with orientation R = R_Z(psi) R_X(u) R_Y(v); the no-slip condition v_c + omega x (-r e_Z) = 0
gives xd, yd; Lagrange's equations in (x, y, psi, u, v) with the two multipliers eliminated by
projecting onto the independent coordinates (psi, u, v) (Lagrange-d'Alembert):
    E_i + (d xd/d qd_i) E_x + (d yd/d qd_i) E_y = 0,   i in (psi, u, v),
then xd, yd and their derivatives are replaced by the constraint. Written M q'' + N = B tau.
Linearised at straight upright rolling (u = psid = 0, vd = Omega0).

Run:  python3 docs/independent/sphere_robot.py     (SymPy only; deterministic; some seconds)
"""
import sympy as sp

R_ = sp.Rational


def fmt(x, n=6):
    z = complex(sp.N(x, 30))
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:+.{n}f}"
    return f"{z.real:+.{n}f} {z.imag:+.{n}f}j"


def roots_of(poly_expr, var):
    rts = sp.Poly(sp.expand(poly_expr), var).nroots(n=30, maxsteps=200)
    return sorted(rts, key=lambda z: (round(float(sp.re(z)), 9), float(sp.im(z))))


def same(a, b):
    return "same" if sp.simplify(a - b) == 0 else "DIFFERENT"


def Rx(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])


def Ry(a):
    return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])


def Rz(a):
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


m, r, J, M, l, g, k_f, T_c, W = sp.symbols('m r J M l g k_f T_c Omega0', positive=True)
eta, k_t, k_e, R_m = sp.symbols('eta k_t k_e R_m', positive=True)
tau_v, tau_u, theta, E = sp.symbols('tau_v tau_u theta E')
sgn = sp.Symbol('sgn_vd')          # sign(vd), the Coulomb friction's direction (= +1 at Omega0 > 0)
P = {m: R_('5.089'), r: R_('0.226'), J: R_('0.11457'), M: R_('1.795'), l: R_('0.065'),
     g: R_('9.81'), k_f: R_('0.57'), T_c: 0, W: R_('0.6283185307'),
     eta: R_('43.26'), k_t: R_('0.00638'), k_e: R_('0.00638'), R_m: R_('0.324')}

names = ['x', 'y', 'psi', 'u', 'v']
q = sp.symbols(' '.join(names))
qd = sp.symbols(' '.join(n + 'd' for n in names))
qdd = sp.symbols(' '.join(n + 'dd' for n in names))
x, y, psi, u, v = q
xd, yd, psid, ud, vd = qd
xdd, ydd, psidd, udd, vdd = qdd


def ddt(e):
    return sum(sp.diff(e, a) * b for a, b in zip(list(q) + list(qd), list(qd) + list(qdd)))


print("Lumped spherical robot (seed 001 §3.2.1, model-specs/sphere_robot.toml): independent SymPy derivation")
print("=" * 78)
print("parameters: " + ", ".join(f"{k}={float(val):g}" for k, val in P.items()))

# ----------------------------------------------------------------------------- kinematics
RL = Rz(psi) * Rx(u)
RS = RL * Ry(v)
Om = (RS.applyfunc(ddt) * RS.T).applyfunc(sp.simplify)     # skew matrix of omega (inertial)
w_in = sp.Matrix([Om[2, 1], Om[0, 2], Om[1, 0]])
w_L = (RL.T * w_in).applyfunc(sp.simplify)
print("\n-- angular velocity in the lean frame (i, j, k), eq. (3.4) --")
print(" omega_L =", [sp.sstr(e) for e in w_L])
c = sp.Matrix([x, y, r])
roll = (c.applyfunc(ddt) + w_in.cross(sp.Matrix([0, 0, -r]))).applyfunc(sp.simplify)
sol = sp.solve([roll[0], roll[1]], [xd, yd], dict=True)[0]
sol = {k_: sp.simplify(val) for k_, val in sol.items()}
print("\n-- rolling constraint v_c + omega x (-r e_Z) = 0, eq. (3.5) --")
print(" xd =", sp.sstr(sp.collect(sp.expand(sol[xd]), [ud, vd])))
print(" yd =", sp.sstr(sp.collect(sp.expand(sol[yd]), [ud, vd])))
print(" z-component of the constraint:", roll[2], "(identically satisfied)")

# ----------------------------------------------------------------------------- Lagrange
T = R_(1, 2) * m * (xd**2 + yd**2) + R_(1, 2) * J * sp.simplify((w_in.T * w_in)[0])
V = 0                                       # mass centre at the geometric centre (eq. 3.10)
print("\n-- energies (3.10) --")
print(" T =", sp.sstr(sp.collect(sp.expand(sp.trigsimp(T)), [m, J])), "   V = 0")
# generalized forces: drive tau_v on v, lean torque tau_u on u, friction -k_f r vd - T_c sign(vd)
Q = {x: 0, y: 0, psi: 0, u: tau_u, v: tau_v - k_f * r * vd - T_c * sgn}
Lg = T - V
Eq = {a: ddt(sp.diff(Lg, ad)) - sp.diff(Lg, a) - Q[a] for a, ad in zip(q, qd)}
ind = [psi, u, v]
indd = [psid, ud, vd]
inddd = [psidd, udd, vdd]
sub_d = {xd: sol[xd], yd: sol[yd]}
sub_dd = {xdd: ddt(sol[xd]), ydd: ddt(sol[yd])}
red = []
for a, ad in zip(ind, indd):
    e = Eq[a] + sp.diff(sol[xd], ad) * Eq[x] + sp.diff(sol[yd], ad) * Eq[y]
    e = e.subs(sub_dd).subs(sub_d)
    red.append(sp.expand(sp.simplify(e)))

Mbar = sp.Matrix([[sp.simplify(sp.diff(e, b)) for b in inddd] for e in red])
Bbar = sp.Matrix([[-sp.diff(e, b) for b in (tau_v, tau_u)] for e in red])
Nbar = sp.Matrix([sp.simplify(sp.expand(e - sum(sp.diff(e, b) * b for b in inddd)
                                        + Bbar[i, 0] * tau_v + Bbar[i, 1] * tau_u))
                  for i, e in enumerate(red)])
print("\n-- reduced equations  M q'' + N = B [tau_v, tau_u],  q = (psi, u, v)  (eq. 3.11) --")
for i, n_ in enumerate(['psi', 'u', 'v']):
    print(f" M[{n_}, :] =", [sp.sstr(sp.factor(sp.trigsimp(e))) for e in Mbar.row(i)])
for i, n_ in enumerate(['psi', 'u', 'v']):
    e = sp.expand(sp.trigsimp(Nbar[i]))
    print(f" N[{n_}]    =", sp.sstr(sp.collect(e, [psid * ud, psid * vd, ud * vd, vd, sgn], sp.factor)))
print(" B =", Bbar.tolist())

# the published (3.11), as read in model-specs/published/sphere_robot.toml (N on the left)
pubM = sp.Matrix([[J, 0, J * sp.sin(u)], [0, m * r**2 + J, 0],
                  [J * sp.sin(u), 0, m * r**2 * sp.cos(u)**2 + J]])
pubN = sp.Matrix([J * sp.cos(u) * ud * vd,
                  -(m * r**2 + J) * sp.cos(u) * psid * vd,
                  (m * r**2 + J) * sp.cos(u) * psid * ud - m * r**2 * sp.sin(2 * u) / 2 * ud * vd
                  + k_f * r * vd + T_c * sgn])
print(" derived - published(3.11) as read (Coulomb written T_c*sign(vd)):  M:",
      sp.simplify(Mbar - pubM).tolist(), " N:", [sp.simplify(e) for e in (Nbar - pubN)])

# conserved vertical spin: the psi row divided by J is d/dt(psid + vd sin u)
Hz = psid + vd * sp.sin(u)
print("\n-- conserved vertical angular velocity --")
print(" omega_Z (inertial) =", sp.sstr(sp.simplify(w_in[2])))
print(" psi row / J - d/dt(psid + vd*sin(u)) =", sp.simplify(red[0] / J - ddt(Hz)),
      "  => psid + vd*sin(u) is constant")

# ----------------------------------------------------------------------------- linearisation
print("\n-- linearisation at u = psid = 0, vd = Omega0, tau_v = k_f r Omega0 + T_c (sgn_vd = 1) --")
acc = Mbar.LUsolve(Bbar * sp.Matrix([tau_v, tau_u]) - Nbar)
acc = acc.subs(sgn, 1)
st = [u, ud, psid, v, vd]
opv = {u: 0, ud: 0, psid: 0, vd: W, tau_v: k_f * r * W + T_c, tau_u: 0, psi: 0, v: 0}
print(" accelerations at the operating point:", [sp.simplify(e.subs(opv)) for e in acc])
f = {ud: acc[1], psid: acc[0], vd: acc[2], u: ud, v: vd}
Jx = sp.Matrix([[sp.simplify(sp.diff(f[s_], z).subs(opv)) for z in st] for s_ in st])
Ju = sp.Matrix([[sp.simplify(sp.diff(f[s_], z).subs(opv)) for z in (tau_v, tau_u)] for s_ in st])
print(" full Jacobian, state [u, ud, psid, v, vd]:")
for i, s_ in enumerate(st):
    print(f"   d({s_})/dt: A =", [sp.sstr(e) for e in Jx.row(i)], " B =", [sp.sstr(e) for e in Ju.row(i)])
print(" (the lateral [u, ud, psid] and longitudinal [v, vd] blocks are decoupled)")

s = sp.Symbol('s')


def tf(A, B, C):
    n = A.shape[0]
    return sp.factor(sp.simplify((C * (s * sp.eye(n) - A).inv() * B)[0]))


A_lon = Jx[3:5, 3:5]
B_lon = Ju[3:5, 0:1]
print("\n-- longitudinal model, x = [v, vd], input tau_v (eqs. 4.2, 4.13, 4.21) --")
print(" A =", A_lon.tolist(), " B =", B_lon.tolist())
H_lon = tf(A_lon, B_lon, sp.Matrix([[0, 1]]))
print(" vd/tau_v =", H_lon)
print("   vs published (4.13) as read, 1/((m*r^2 + J)*(s + k_f*r)):",
      same(H_lon, 1 / ((m * r**2 + J) * (s + k_f * r))), "(erratum: the printed pole lacks the /(m r^2 + J))")
print(" poles:", ", ".join(fmt(z, 4) for z in roots_of((s * sp.eye(2) - A_lon.subs(P)).det(), s)),
      "  (printed (4.13), (4.21): -k_f r =", fmt((-k_f * r).subs(P), 4) + ")")
print(" DC gain vd/tau_v =", fmt(sp.limit(H_lon, s, 0).subs(P), 4), "(rad/s)/(N m) = 1/(k_f r)")

A_lat = Jx[0:3, 0:3]
B_lat = Ju[0:3, 1:2]
print("\n-- lateral model, x = [u, ud, psid], input tau_u (eqs. 4.3, 4.4, 4.15-4.17) --")
print(" A =", A_lat.tolist(), " B =", B_lat.tolist())
Hu = tf(A_lat, B_lat, sp.Matrix([[1, 0, 0]]))
Hp = tf(A_lat, B_lat, sp.Matrix([[0, 0, 1]]))
print(" u/tau_u    =", Hu, "  vs (4.17):", same(Hu, 1 / ((m * r**2 + J) * (s**2 + W**2))))
print(" psid/tau_u =", Hp, "  vs (4.16)-(4.17):", same(Hp, -W / ((m * r**2 + J) * (s**2 + W**2))))
print(" characteristic polynomial:", sp.factor((s * sp.eye(3) - A_lat).det()))
print(" poles:", ", ".join(fmt(z, 4) for z in roots_of((s * sp.eye(3) - A_lat.subs(P)).det(), s)),
      "  (the 0 is psid + Omega0*u, uncontrollable from tau_u)")
Ctr = sp.Matrix.hstack(B_lat, A_lat * B_lat, A_lat**2 * B_lat)
print(" controllability matrix rank:", Ctr.rank(), "of 3")
print(" DC gain u/tau_u =", fmt(Hu.subs(s, 0).subs(P), 4), "rad/(N m)")

B_th = B_lat * M * g * l
print("\n-- lateral model with the pendulum tilt, tau_u = M g l theta (eqs. 4.18-4.20) --")
Hth = tf(A_lat, B_th, sp.Matrix([[1, 0, 0]]))
print(" u/theta =", Hth, "  vs (4.19) as read:", same(Hth, M * g * l / ((m * r**2 + J) * (s**2 + W**2))))
print(" poles: +/- j*Omega0 =", fmt(sp.I * W.subs(P), 4), "and 0;  DC gain u/theta = M g l/((m r^2 + J) Omega0^2) =",
      fmt(Hth.subs(s, 0).subs(P), 4))
print(" open-loop period 2*pi/Omega0 =", fmt(2 * sp.pi / W.subs(P), 4), "s")

# ----------------------------------------------------------------------------- voltage model
print("\n-- voltage model (sphere_robot_voltage.toml): tau_v = eta k_t (E - k_e eta vd)/R_m (eqs. 4.5, 4.10) --")
tv = eta * k_t * (E - k_e * eta * vd) / R_m
acc_E = acc.subs(tau_v, tv)
opE = dict(opv)
opE.pop(tau_v)
opE[E] = R_m * (k_f * r * W + T_c) / (eta * k_t) + eta * k_e * W
print(" steady voltage E0 =", sp.sstr(opE[E]), "=", fmt(opE[E].subs(P), 4),
      "V;  residual", sp.simplify(acc_E[2].subs(opE)))
a_vv = sp.simplify(sp.diff(acc_E[2], vd).subs(opE))
b_vE = sp.simplify(sp.diff(acc_E[2], E).subs(opE))
print(" d(vd)/dt = a*vd + b*E:  a =", a_vv, "  b =", b_vE)
H_E = sp.factor(b_vE / (s - a_vv))
print(" vd/E =", H_E)
print(" pole =", fmt(a_vv.subs(P), 4), "1/s  (back-EMF part", fmt((-eta**2 * k_e * k_t / (R_m * (m * r**2 + J))).subs(P), 4),
      ");  DC gain =", fmt((-b_vE / a_vv).subs(P), 4), "(rad/s)/V")
pub_pole = -(k_f * r + eta**2 * k_e * k_t / (R_m * (m * r**2 + J)))
pub_gain = eta * k_t / (R_m * (m * r**2 + J)) / (-pub_pole)
print(" printed (4.12)/(4.14) as read: pole =", fmt(pub_pole.subs(P), 4), " DC gain =", fmt(pub_gain.subs(P), 4),
      "  (erratum: k_f r not divided by m r^2 + J)")
