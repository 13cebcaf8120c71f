"""One-off generator for tests/cases (the data files are what is committed)."""
import copy, json, os, shutil
EXAMPLES = os.path.join(os.path.dirname(__file__), '..', '..', 'examples')
# the compatible variant of the paper's example (rho_y rate 1, alpha_y = 49/50): every case tests one thing
BASE = json.load(open(os.path.join(EXAMPLES, 'hou-cheng-2024-compatible.json')))
PAPER = json.load(open(os.path.join(EXAMPLES, 'hou-cheng-2024.json')))
ROOT = os.path.dirname(os.path.abspath(__file__))
for entry in os.listdir(ROOT):
    if os.path.isdir(os.path.join(ROOT, entry)):
        shutil.rmtree(os.path.join(ROOT, entry))

def case(name, exit_code, mutate=None, *, raw=None, contains=(), failed=(), passed=(), note="", args=(),
         exit_without_args=None):
    d = os.path.join(ROOT, name)
    os.makedirs(d)
    if raw is not None:
        mode = 'wb' if isinstance(raw, bytes) else 'w'
        with open(os.path.join(d, 'design.json'), mode) as f:
            f.write(raw)
    else:
        data = copy.deepcopy(BASE)
        data['name'] = name
        if mutate:
            r = mutate(data)
            if r is not None:
                data = r
        text = json.dumps(data, indent=1)
        with open(os.path.join(d, 'design.json'), 'w') as f:
            f.write(text)
    exp = {"exit": exit_code, "contains": list(contains), "failed": list(failed), "passed": list(passed)}
    if note: exp["note"] = note
    if args: exp["args"] = list(args)
    if exit_without_args is not None: exp["exit_without_args"] = exit_without_args
    with open(os.path.join(d, 'expect.json'), 'w') as f:
        json.dump(exp, f, indent=1)

def gains(**kw):
    def m(d):
        d['gains'].update(kw)
    return m

def setp(path, value):
    def m(d):
        cur = d
        for p in path[:-1]:
            cur = cur[p]
        cur[path[-1]] = value
    return m

def delp(path):
    def m(d):
        cur = d
        for p in path[:-1]:
            cur = cur[p]
        del cur[path[-1]]
    return m

def seq(*ms):
    def m(d):
        for f in ms:
            r = f(d)
            if r is not None:
                d = r
        return d
    return m

# Raw JSON text is used where a float would change the number written.
def rawgain(name, text):
    data = copy.deepcopy(BASE); data['name'] = 'x'
    s = json.dumps(data, indent=1)
    old = f'"{name}": ' + json.dumps(data['gains'][name])
    assert old in s, old
    return s.replace(old, f'"{name}": {text}')

# ---- pass (exit 0)
case('pass-reference', 0, passed=['C0','C1','C2','C3','C4','C5'], contains=['49/50', '98/125'])
case('pass-no-claims-no-initial-state', 0, seq(delp(['alpha_bar']), delp(['initial_state'])))
case('pass-rational-strings', 0, gains(h4="3/2", h5="8/5", a2="1/10"))
case('pass-schedule-periodic', 0, setp(['switching'], {"schedule": [{"at": 0, "graph": "G1"}, {"at": 0.1, "graph": "G2"}, {"at": 0.25, "graph": "G3"}], "period": 0.4}))
case('pass-sequence-not-repeating-connected-tail', 0, seq(setp(['graphs','G4'], [[1,2],[2,3],[3,4],[4,5]]), setp(['switching'], {"sequence": ["G1","G2","G4"], "dwell_time": 0.1, "repeat": False})))
case('pass-edge-override', 0, setp(['performance','edges'], {"2-1": {"y": {"family": "exponential", "rho0": 6, "rho_inf": 0.2, "rate": 0.8}}}))
case('pass-dimension-2', 0, seq(setp(['dimension'], 2), setp(['initial_state'], {"x": [[-0.5,0],[1,0.5],[2.5,1],[1.5,0],[2,0.2]], "v": [[1.5,0],[-0.5,0],[-2.5,0.1],[-3,0],[-2,0]]})))
case('pass-single-agent', 0, seq(setp(['agents'], 1), setp(['graphs'], {"G": []}), setp(['switching'], {"sequence": ["G"], "dwell_time": 1}), delp(['initial_state'])))
case('pass-c2-by-1e-17', 0, raw=rawgain('h3', '4.13600000000000001'), passed=['C2'])
case('pass-claim-equals-sup', 0, setp(['alpha_bar'], {"y": 0.98, "z": "98/125"}))
case('pass-a3-just-inside', 0, raw=json.dumps(BASE).replace('"x": [-0.5, 1, 2.5, 1.5, 2]', '"x": [-0.5, 4.49999999999999999999, 2.5, 1.5, 2]'))
case('pass-schema-key', 0, setp(['$schema'], "../schemas/design.schema.json"))
case('pass-chain-rule', 0, setp(['jacobian'], 'chain-rule'))
case('pass-expression-y', 0, setp(['performance','y'], {"expr": "4.9*exp(-t) + 0.1"}), contains=['49/50'])
# ---- fail (exit 1)
case('fail-c1-zero-slack', 1, gains(h1=6.25, h4=1, h6=1), failed=['C1'], passed=['C0','C2','C3','C4','C5'])
case('fail-c1-by-1e-17', 1, raw=rawgain('h1', '6.2499999999999999975').replace('"h4": 1.5', '"h4": 1').replace('"h6": 1.5', '"h6": 1'), failed=['C1'])
case('fail-c2-zero-slack', 1, gains(h3=4.136), failed=['C2'], passed=['C1'])
case('fail-c2-by-1e-17', 1, raw=rawgain('h3', '4.13599999999999999'), failed=['C2'], passed=['C1','C3','C4','C5'])
case('fail-c3-zero-slack', 1, gains(h4=1.176), failed=['C3'], passed=['C5'])
case('fail-c4', 1, gains(a2=1), failed=['C4'])
case('fail-c5-zero-slack', 1, gains(h5=1.5), failed=['C5'])
case('fail-c0-zero-gain', 1, gains(a4=0), failed=['C0'])
case('fail-c0-negative-phi', 1, gains(phi=-1), failed=['C0', 'C3', 'C4'])
case('fail-claim-below-sup', 1, setp(['alpha_bar','y'], 0.97), contains=['alpha_bar.y'])
case('fail-claim-z-by-1e-17', 1, raw=json.dumps(BASE).replace('"z": 0.8}', '"z": 0.78399999999999999999}'), contains=['alpha_bar.z'])
case('fail-a2-union-disconnected', 1, seq(setp(['graphs','G3'], [[2,4]]), setp(['graphs','G2'], [[2,3]])), contains=['A2'], failed=[])
case('fail-a2-tail-disconnected', 1, setp(['switching','repeat'], False), contains=['A2'])
case('fail-a3-on-boundary', 1, raw=json.dumps(BASE).replace('"x": [-0.5, 1, 2.5, 1.5, 2]', '"x": [-0.5, 4.5, 2.5, 1.5, 2]'), contains=['A3'])
case('fail-rho-tends-to-zero', 1, setp(['performance','y'], {"expr": "5*exp(-t)"}), failed=['C2'])
case('fail-rho-negative', 1, setp(['performance','z'], {"expr": "cos(t) + 0.5"}), failed=['C3'])
case('fail-rho-not-c1', 1, setp(['performance','y'], {"expr": "Piecewise((5 - 2*t, t < 2), (1, True))"}), failed=['C2'])
case('fail-family-rho-inf-zero', 1, setp(['performance','y','rho_inf'], 0), failed=['C2'])
# F1, funnel compatibility (beyond the paper)
case('fail-f1-paper-counterexample', 1, lambda d: dict(PAPER, name='fail-f1-paper-counterexample'), passed=['C0','C1','C2','C3','C4','C5'],
     contains=['the conditions of Theorem 1 hold, its conclusion does not', '"F1 fails', '"counterexample": {'])
# F1 failing after t = 0 fails closed; the folder keeps its name, the opt-out restores the warning
LATE_Y = setp(['performance','y'], {"family": "exponential", "rho0": 9.9, "rho_inf": 0.1, "rate": 0.5})
case('pass-f1-fails-later-warning', 1, LATE_Y, passed=['C0','C1','C2','C3','C4','C5'],
     contains=['F1 (funnel compatibility, not part of the paper) fails for t in [0.0712505, 7.56546], '
               'and no proof covers it',
               'check fails closed', '"holds": false', '"assurance": null'],
     note="F1 fails on [0.071, 7.57] with no counterexample at t = 0 and no proof: fails closed by default")
case('pass-f1-fails-later-allow-warning', 0, LATE_Y, args=['--allow-f1-warning'], exit_without_args=1,
     contains=['F1 (funnel compatibility, not part of the paper) fails for t in', '"holds": false',
               '"allow_f1_warning": true', '"assurance": "conditions-and-simulation"'],
     note="the same design with --allow-f1-warning: a warning, PASS at the level of conditions and simulations")
case('pass-f1-piecewise-holds', 0, setp(['performance','y'], {"expr": "Piecewise((2 - 0.5*t**2, t < 1), (0.1 + 1.4*exp(-5*(t - 1)/7), True))"}))
# ---- invalid (exit 2)
case('invalid-unknown-top-key', 2, setp(['gainz'], {}), contains=['gainz'])
case('invalid-gain-typo', 2, gains(h7=1), contains=['gains.h7'])
case('invalid-missing-graphs', 2, delp(['graphs']), contains=['graphs'])
case('invalid-node-out-of-range', 2, setp(['graphs','G1'], [[1,2],[3,6]]), contains=['graphs.G1[1]', 'node 6'])
case('invalid-self-loop', 2, setp(['graphs','G1'], [[1,1]]), contains=['graphs.G1[0]', 'self-loop'])
case('invalid-duplicate-edge-reversed', 2, setp(['graphs','G1'], [[1,2],[2,1]]), contains=['graphs.G1[1]', 'duplicate'])
case('invalid-unknown-graph', 2, setp(['switching','sequence'], ["G1","G9"]), contains=['switching.sequence[1]'])
case('invalid-dwell-zero', 2, setp(['switching','dwell_time'], 0), contains=['switching.dwell_time'])
case('invalid-dwell-negative', 2, setp(['switching','dwell_time'], -0.1), contains=['switching.dwell_time'])
case('invalid-schedule-not-increasing', 2, setp(['switching'], {"schedule": [{"at": 0, "graph": "G1"}, {"at": 0.2, "graph": "G2"}, {"at": 0.2, "graph": "G3"}]}), contains=['switching.schedule[2].at'])
case('invalid-schedule-not-from-zero', 2, setp(['switching'], {"schedule": [{"at": 0.1, "graph": "G1"}]}), contains=['switching.schedule[0].at'])
case('invalid-period-too-short', 2, setp(['switching'], {"schedule": [{"at": 0, "graph": "G1"}, {"at": 0.5, "graph": "G2"}], "period": 0.5}), contains=['switching.period'])
case('invalid-expr-import', 2, setp(['performance','z'], {"expr": "__import__('os').system('echo pwned')"}), contains=['performance.z.expr'])
case('invalid-expr-attribute', 2, setp(['performance','z'], {"expr": "t.__class__"}), contains=['performance.z.expr'])
case('invalid-expr-huge-power', 2, setp(['performance','z'], {"expr": "t**(9**9**9)"}), contains=['performance.z.expr'])
case('invalid-expr-unknown-name', 2, setp(['performance','y'], {"expr": "x + 1"}), contains=['performance.y.expr'])
case('invalid-edge-override-expr', 2, setp(['performance','edges'], {"1-2": {"z": {"expr": "lambda: 1"}}}), contains=['performance.edges.1-2.z.expr'])
case('invalid-nan', 2, raw=json.dumps(BASE).replace('"h1": 10', '"h1": NaN'), contains=['gains.h1'])
case('invalid-infinity', 2, raw=json.dumps(BASE).replace('"rho0": 5', '"rho0": Infinity'), contains=['performance.y.rho0'])
case('invalid-huge-digits', 2, raw=json.dumps(BASE).replace('"h1": 10', '"h1": 1' + '0' * 100000), contains=['gains.h1'])
case('invalid-huge-exponent', 2, raw=json.dumps(BASE).replace('"h1": 10', '"h1": 1e999999999'), contains=['gains.h1'])
case('invalid-not-utf8', 2, raw=b'{"name": "\xff\xfe"}', contains=['UTF-8'])
case('invalid-not-json', 2, raw='{"schema_version": 1,', contains=['not valid JSON'])
case('invalid-empty-file', 2, raw='', contains=['not valid JSON'])
case('invalid-top-level-array', 2, raw='[1, 2]', contains=['JSON object'])
case('invalid-deep-nesting', 2, raw='[' * 100000 + ']' * 100000, contains=['nesting'])
case('invalid-duplicate-key', 2, raw=json.dumps(BASE).replace('"agents": 5', '"agents": 5, "agents": 6'), contains=['duplicate key'])
case('invalid-zero-agents', 2, setp(['agents'], 0), contains=['agents'])
case('invalid-agents-float', 2, setp(['agents'], 5.5), contains=['agents'])
case('invalid-initial-state-length', 2, setp(['initial_state','v'], [1, 2]), contains=['initial_state.v'])
case('invalid-missing-gain-for-check', 2, delp(['gains','h6']), contains=['gains.h6'])
case('invalid-edge-override-unknown-edge', 2, setp(['performance','edges'], {"1-3": {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1}}}), contains=['performance.edges.1-3'])
case('invalid-schema-version', 2, setp(['schema_version'], 2), contains=['schema_version'])
case('invalid-jacobian', 2, setp(['jacobian'], 'other'), contains=['jacobian'])
case('invalid-performance-shape', 2, setp(['performance','y'], {"rho0": 5}), contains=['performance.y'])
case('invalid-gain-bool', 2, gains(h1=True), contains=['gains.h1'])
case('invalid-gain-string', 2, gains(h1="ten"), contains=['gains.h1'])
print(len(os.listdir(ROOT)), 'cases')
