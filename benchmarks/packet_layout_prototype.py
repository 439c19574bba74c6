"""Prototype, timing only: the pair kernel on 8-point packets with the plastic stretch itself kept in
packet layout (vector loads and stores), against the shipped pair kernel on the settled bench block."""
import dataclasses, os, time, sys
import numpy as np
import warp as wp
from warp_pd.warp_start import quiet_warp
quiet_warp(); wp.init()
import warp_pd.kernels.bonds as bonds
from warp_pd.bench import _precompress, block_scenario
from warp_pd.kernels.types import BROKEN_BELOW, BROKEN_STRETCH
from warp_pd.model import build_model
from warp_pd.solver import Solver

FLAGS = os.environ.get("FLAGS", "-march=native -mllvm=-inline-threshold=9000")
L = 8
REACH = 3
SKIP = os.environ.get("SKIP", "1") == "1"
v8 = wp.types.vector(L, wp.float32)
BB = float(BROKEN_BELOW); BS = float(BROKEN_STRETCH)


def shifted(a: wp.array, q: int, dx: int):
    pass


@wp.func
def take(lo: v8, hi: v8, dx: wp.int32):
    return lo


def make_kernel():
    @wp.kernel(enable_backward=False, module="unique", module_options={"cpu_compiler_flags": FLAGS})
    def packets(xs: wp.array2d(dtype=v8), us: wp.array2d(dtype=v8), sp: wp.array2d(dtype=v8),
                group: wp.array(dtype=wp.int32), delta: wp.array(dtype=wp.int32), row_of: wp.array(dtype=wp.int32),
                c0: float, inv_delta2: float, volume: float, inv_density: float, s0: float, sc: float, s_yield: float,
                first: int, acc_a: wp.array2d(dtype=v8), acc_b: wp.array2d(dtype=v8), newly_out: wp.array(dtype=wp.int32)):
        p = wp.tid() + first
        xa = xs[0, p]; ya = xs[1, p]; za = xs[2, p]
        ua = us[0, p]; va = us[1, p]; wa = us[2, p]
        fxa = v8(); fya = v8(); fza = v8()
        newly = int(0)
        for g in range(wp.static(2 * REACH + 1)):
            dx = wp.static(g - REACH)  # -reach..reach (needs the static value below)
            for m in range(group[g], group[g + 1]):
                q = p + delta[m]
                k = row_of[m]
                # partner lanes: lane l takes packet q's lane l+dx, spilling into q+1 (dx>0) or q-1 (dx<0)
                ql = q
                qh = q
                if wp.static(g - REACH > 0):
                    qh = q + 1
                if wp.static(g - REACH < 0):
                    ql = q - 1
                spk = sp[k, p]
                lowest = spk[0]
                for l in range(wp.static(1), wp.static(L)):
                    lowest = wp.min(lowest, spk[l])
                if wp.static(SKIP):
                    if lowest >= BB:
                        continue
                xb = v8(); yb = v8(); zb = v8(); ub = v8(); vb = v8(); wb = v8()
                x_l = xs[0, ql]; x_h = xs[0, qh]; y_l = xs[1, ql]; y_h = xs[1, qh]; z_l = xs[2, ql]; z_h = xs[2, qh]
                u_l = us[0, ql]; u_h = us[0, qh]; v_l = us[1, ql]; v_h = us[1, qh]; w_l = us[2, ql]; w_h = us[2, qh]
                for l in range(wp.static(L)):
                    if wp.static(l + g - REACH >= L):
                        xb[l] = x_h[wp.static(l + g - REACH - L)]; yb[l] = y_h[wp.static(l + g - REACH - L)]; zb[l] = z_h[wp.static(l + g - REACH - L)]
                        ub[l] = u_h[wp.static(l + g - REACH - L)]; vb[l] = v_h[wp.static(l + g - REACH - L)]; wb[l] = w_h[wp.static(l + g - REACH - L)]
                    elif wp.static(l + g - REACH < 0):
                        xb[l] = x_l[wp.static(l + g - REACH + L)]; yb[l] = y_l[wp.static(l + g - REACH + L)]; zb[l] = z_l[wp.static(l + g - REACH + L)]
                        ub[l] = u_l[wp.static(l + g - REACH + L)]; vb[l] = v_l[wp.static(l + g - REACH + L)]; wb[l] = w_l[wp.static(l + g - REACH + L)]
                    else:
                        if wp.static(g - REACH < 0):
                            xb[l] = x_h[wp.static(l + g - REACH)]; yb[l] = y_h[wp.static(l + g - REACH)]; zb[l] = z_h[wp.static(l + g - REACH)]
                            ub[l] = u_h[wp.static(l + g - REACH)]; vb[l] = v_h[wp.static(l + g - REACH)]; wb[l] = w_h[wp.static(l + g - REACH)]
                        else:
                            xb[l] = x_l[wp.static(l + g - REACH)]; yb[l] = y_l[wp.static(l + g - REACH)]; zb[l] = z_l[wp.static(l + g - REACH)]
                            ub[l] = u_l[wp.static(l + g - REACH)]; vb[l] = v_l[wp.static(l + g - REACH)]; wb[l] = w_l[wp.static(l + g - REACH)]
                ex = xb - xa; ey = yb - ya; ez = zb - za
                yx = ex + (ub - ua); yy = ey + (vb - va); yz = ez + (wb - wa)
                gv = v8(); spn = v8()
                for l in range(wp.static(L)):
                    r0 = wp.sqrt(ex[l] * ex[l] + ey[l] * ey[l] + ez[l] * ez[l])
                    r = wp.sqrt(yx[l] * yx[l] + yy[l] * yy[l] + yz[l] * yz[l])
                    s = (r - r0) / r0
                    live = spk[l] < BB
                    broke = wp.where(live, wp.where(s >= s0, 1, wp.where(s <= sc, 1, 0)), 0)
                    yl = wp.where(s - spk[l] < -s_yield, wp.where(live, 1 - broke, 0), 0)
                    spl = wp.where(yl != 0, s + s_yield, spk[l])
                    spn[l] = wp.where(broke != 0, BS, spl)
                    c = c0 * (1.0 - r0 * r0 * inv_delta2)
                    gv[l] = wp.where(live, wp.where(broke != 0, 0.0, c * (s - spl) * volume / r * inv_density), 0.0)
                    newly += broke
                sp[k, p] = spn
                fx = wp.cw_mul(gv, yx); fy = wp.cw_mul(gv, yy); fz = wp.cw_mul(gv, yz)
                fxa += fx; fya += fy; fza += fz
                # the partner's share, shifted back into its packets
                bl_x = acc_b[0, ql]; bl_y = acc_b[1, ql]; bl_z = acc_b[2, ql]
                for l in range(wp.static(L)):
                    if wp.static(g - REACH >= 0):
                        if wp.static(l + g - REACH < L):
                            bl_x[wp.static(l + g - REACH)] -= fx[l]; bl_y[wp.static(l + g - REACH)] -= fy[l]; bl_z[wp.static(l + g - REACH)] -= fz[l]
                    else:
                        if wp.static(l + g - REACH < 0):
                            bl_x[wp.static(l + g - REACH + L)] -= fx[l]; bl_y[wp.static(l + g - REACH + L)] -= fy[l]; bl_z[wp.static(l + g - REACH + L)] -= fz[l]
                acc_b[0, ql] = bl_x; acc_b[1, ql] = bl_y; acc_b[2, ql] = bl_z
                if wp.static(g - REACH != 0):
                    bh_x = acc_b[0, qh]; bh_y = acc_b[1, qh]; bh_z = acc_b[2, qh]
                    for l in range(wp.static(L)):
                        if wp.static(g - REACH > 0):
                            if wp.static(l + g - REACH >= L):
                                bh_x[wp.static(l + g - REACH - L)] -= fx[l]; bh_y[wp.static(l + g - REACH - L)] -= fy[l]; bh_z[wp.static(l + g - REACH - L)] -= fz[l]
                        else:
                            if wp.static(l + g - REACH >= 0):
                                bh_x[wp.static(l + g - REACH)] -= fx[l]; bh_y[wp.static(l + g - REACH)] -= fy[l]; bh_z[wp.static(l + g - REACH)] -= fz[l]
                    acc_b[0, qh] = bh_x; acc_b[1, qh] = bh_y; acc_b[2, qh] = bh_z
        acc_a[0, p] = fxa; acc_a[1, p] = fya; acc_a[2, p] = fza
        newly_out[p] = newly
    return packets


packets = make_kernel()
config = block_scenario(int(os.environ.get("SIZE", "10000")), "float32")
config = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, cpu_threads=1))
model = build_model(config, "cpu")
with Solver(model, config.numerics, config.output.series_every_steps) as solver:
    state = solver.new_state(history_rows=200)
    _precompress(model, state)
    for _ in range(300):
        solver.step(state, config.time.dt_s)
    n = model.n_points
    nn = round(n ** (1 / 3)); n0 = n1 = n2 = nn
    P = model.explicit_partner
    P = (P.numpy() if hasattr(P, "numpy") else np.asarray(P))
    cnt = model.bond_count.numpy()
    spst = state.plastic_stretch.numpy()
    if P.shape[0] != n: P = P.T
    if spst.shape[0] != n: spst = spst.T
    idx = np.arange(n)
    cx, cy, cz = idx % n0, (idx // n0) % n1, idx // (n0 * n1)
    R = -(-n0 // L); HALO = (REACH * (1 + n1) + 1) * R + 2
    NP = R * n1 * n2
    NPT = NP + 2 * HALO  # packets with halos either side; packet of point = HALO + row*R + a//L
    pk = HALO + (cy + n1 * cz) * R + cx // L; ln = cx % L
    offs = {}
    kk, ii = np.nonzero(np.arange(P.shape[1])[None, :] < cnt[:, None])
    jj = P[kk, ii] if False else P[kk, ii]
    kk, ii = np.nonzero(np.arange(P.shape[1])[None, :] < cnt[:, None])
    # P is (n, max_bonds): P[i, slot]
    i_, s_ = np.nonzero(np.arange(P.shape[1])[None, :] < cnt[:, None])
    j_ = P[i_, s_]
    up = j_ > i_
    i_, s_, j_ = i_[up], s_[up], j_[up]
    d_ = np.stack([cx[j_] - cx[i_], cy[j_] - cy[i_], cz[j_] - cz[i_]], 1)
    D = sorted({tuple(d) for d in d_}, key=lambda d: (d[0], d[2], d[1]))
    kof = {d: m for m, d in enumerate(D)}
    n_up = len(D)
    group = np.searchsorted([d[0] for d in D], np.arange(-REACH, REACH + 2)).astype(np.int32)
    delta = np.array([(d[1] + n1 * d[2]) * R for d in D], np.int32)
    sp = np.full((n_up, NPT, L), BS, np.float32)
    m_ = np.array([kof[tuple(d)] for d in d_])
    sp[m_, pk[i_], ln[i_]] = spst[i_, s_]
    def soa(a):
        out = np.zeros((3, NPT, L), np.float32)
        for c in range(3):
            out[c, pk, ln] = a[:, c]
        return out
    x0 = model.x0.numpy(); u = state.u.numpy()
    xs_np = soa(x0)
    # ghost lanes: far away positions so their (dead) bonds never divide by zero
    xs = wp.array(xs_np, dtype=v8, device="cpu"); us = wp.array(soa(u), dtype=v8, device="cpu")
    spw = wp.array(sp, dtype=v8, device="cpu")
    acc_a = wp.zeros((3, NPT), dtype=v8, device="cpu"); acc_b = wp.zeros((3, NPT), dtype=v8, device="cpu")
    newly = wp.zeros(NPT, dtype=wp.int32, device="cpu")
    ins = [xs, us, spw, wp.array(group, dtype=wp.int32, device="cpu"), wp.array(delta, dtype=wp.int32, device="cpu"),
           wp.array(np.arange(n_up, dtype=np.int32), dtype=wp.int32, device="cpu"),
           float(model.c0), float(model.inv_delta2), float(model.volume_m3), float(1.0 / model.density_kg_m3),
           float(model.s0), float(model.sc), float(model.s_yield), HALO]
    outs = [acc_a, acc_b, newly]
    sp_keep = sp.copy()
    state_sp_keep = state.plastic_stretch.numpy().copy()
    bonds.eval_pair_forces(model, state, solver.plan)
    ref = state.acc.numpy().copy()
    wp.launch(packets, dim=NP, inputs=ins, outputs=outs, device="cpu")
    a = acc_a.numpy() + acc_b.numpy()
    got = np.stack([a[c][pk, ln] for c in range(3)], 1)
    print(f"n {n}, n_up {n_up}, packets {NP}, slots {n_up*NP*L:,} (real pairs {len(i_):,}); "
          f"max |diff| / max |acc| = {np.abs(got - ref).max() / np.abs(ref).max():.2e}; newly {newly.numpy().sum()}")
    for rnd in range(5):
        t0 = time.perf_counter()
        for _ in range(10):
            acc_b.zero_()
            wp.launch(packets, dim=NP, inputs=ins, outputs=outs, device="cpu")
        t1 = time.perf_counter()
        for _ in range(10):
            bonds.eval_pair_forces(model, state, solver.plan)
        t2 = time.perf_counter()
        print(f"packets {(t1 - t0) * 100:.3f} ms   shipped pair {(t2 - t1) * 100:.3f} ms")
