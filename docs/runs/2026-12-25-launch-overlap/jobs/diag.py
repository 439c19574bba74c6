import ctypes, warp as wp
wp.config.quiet = True
wp.init()
from warp_pd import cuda_graph as cg
from warp_pd.kernels.grid_dependency import waiting_kernels
print("driver", cg._driver())
try:
    c = ctypes.CDLL("libcuda.so.1")
    for n in cg._SIGNATURES: print(n, hasattr(c, n))
except OSError as e: print(e)
d = wp.get_device("cuda:0"); print("arch", d.arch)
import sys; sys.path.insert(0, "/tmp")
from t.conftest import Sim
from t.test_contact import _pushed_plate
from warp_pd.solver import Solver, Stepper
cfg = _pushed_plate(); sim = Sim(cfg, "cuda:0")
with Solver(sim.model, cfg.numerics, 1, update="beside") as solver:
    state = solver.new_state(history_rows=10)
    st = Stepper(solver, state, cfg.time.dt_s, block=4)
    print("plan overlap", solver.plan.overlap)
    solver.allocate(state)
    with wp.ScopedCapture(device="cuda:0", force_module_load=True) as cap:
        for _ in range(4): solver.step(state, cfg.time.dt_s)
    g = cap.graph
    ks = waiting_kernels(); print("waiting kernels", len(ks))
    for k in ks:
        ex = k.module.execs; print(k.key, list(ex.keys()), [(e.compile_arch) for e in ex.values()], k.module.options.get("block_dim"))
        for e in ex.values():
            try: print("  fwd", e.get_kernel_hooks(k).forward)
            except Exception as err: print("  err", repr(err))
    print("waiting fns", cg.waiting_functions(d))
    cuda = cg._driver()
    for node in cg._nodes(cuda, g.graph):
        kind = ctypes.c_int(); cuda.cuGraphNodeGetType(node, ctypes.byref(kind))
        print("node", node, kind.value, cg._function(cuda, node), [(u, e.type) for u, e in (cg.dependencies(cuda, node) or [])])
    up, down = [], []
    for node in cg._nodes(cuda, g.graph):
        if cg._function(cuda, node) in cg.waiting_functions(d):
            e = cg.dependencies(cuda, node)
            a, b = ctypes.c_void_p(e[0][0]), ctypes.c_void_p(node)
            print("remove v2", cuda.cuGraphRemoveDependencies_v2(g.graph, ctypes.byref(a), ctypes.byref(b), None, 1))
            ed = cg.EdgeData(from_port=2, to_port=0, type=1)
            print("add v2", cuda.cuGraphAddDependencies_v2(g.graph, ctypes.byref(a), ctypes.byref(b), ctypes.byref(ed), 1))
            ed = cg.EdgeData(from_port=1, to_port=0, type=1)
            print("add v2 port1", cuda.cuGraphAddDependencies_v2(g.graph, ctypes.byref(a), ctypes.byref(b), ctypes.byref(ed), 1))
            print("restore", cuda.cuGraphAddDependencies_v2(g.graph, ctypes.byref(a), ctypes.byref(b), None, 1))
            break
    print("overlap", cg.overlap_kernels(g))
    for node in cg._nodes(cuda, g.graph): print("after", node, cg._function(cuda, node), [(u, e.from_port, e.type) for u, e in (cg.dependencies(cuda, node) or [])])
    wp.capture_launch(g); wp.synchronize(); print("launched")
