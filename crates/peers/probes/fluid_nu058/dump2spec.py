import json, sys
# usage: dump2spec.py template_specimen.json dump.lammpstrj STEP rate dt out.json
tpl, dump, step, rate, dt, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), sys.argv[6]
sp = json.load(open(tpl))
lines = open(dump).read().split('\n')
k = 0
while k < len(lines):
    if lines[k] == 'ITEM: TIMESTEP' and int(lines[k+1]) == step:
        n = int(lines[k+3]); base = k + 9
        rows = [lines[base+i].split() for i in range(n)]
        break
    k += 1
else:
    sys.exit('no frame')
rows.sort(key=lambda r: int(r[0]))
sp['pos'] = [[float(r[3]), float(r[4]), float(r[5])] for r in rows]
sp['vel'] = [[float(r[6]), float(r[7]), float(r[8])] for r in rows]
sp['omega'] = [[float(r[9]), float(r[10]), float(r[11])] for r in rows]
sp['contacts'] = []
L = sp['lx']
sp['le_offset'] = (rate * L * step * dt) % L
json.dump(sp, open(out, 'w'))
print('frame', step, 'offset', sp['le_offset'])
