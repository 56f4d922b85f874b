"""The collision table in the layout of the paper's Tables 1 and 2, and a run summary."""


def collision_rows(events):
    """The rows of the table: the switches to l-l control, in order."""
    return [e for e in events if e['kind'] == 'switch_to_ll']


def format_collision_table(events, title='Collision information'):
    """No., t, l_13^d, l_23^d, case, as the paper prints them (4 decimals); a designed
    strategy's rows add who yields, P_x, the phase's T_r and the design."""
    rows = collision_rows(events)
    designed = any(e.get('design', '').startswith('lookahead') for e in rows)
    head = f"{'No.':>4}  {'t':>9}  {'l13d':>9}  {'l23d':>9}  case"
    if designed:
        head += f"     {'robot':<11} {'P_x':>17}  {'T_r':>5}  design"
    lines = [title, head]
    for i, e in enumerate(rows, 1):
        l13, l23 = e['l_desired']
        line = f"{i:>4}  {e['t']:>9.4f}  {l13:>9.4f}  {l23:>9.4f}  {e['case']:<7}"
        if designed:
            px = '({:.2f}, {:.2f})'.format(*e['target']) if e.get('target') else '-'
            T_r = e.get('T_r')
            line += (f"  {e['robot']:<11} {px:>17}  "
                     f"{'-' if T_r is None else format(T_r, '.2f'):>5}  {e['design']}")
        lines.append(line.rstrip())
    if len(lines) == 2:
        lines.append('   (no collision detected)')
    return '\n'.join(lines)


def format_run_summary(result):
    """A few lines with the verdicts and the numbers behind them."""
    m = result['metrics']
    p = result['parameters']
    D, R_bar = p['D'], p['R_bar']
    md = m['min_distance']
    far = max(m['max_distance_from_reference'].items(), key=lambda kv: kv[1])
    fe = ', '.join(f'{k} {v:.3g}' for k, v in m['final_formation_error'].items())
    ll = m['ll_target_error_max']
    lines = [
        f"switches to l-l: {m['switches']}   unresolved collisions: {m['unresolved']}",
        f"closest pair: {md['pair']} {md['value']:.4f} at t = {md['t']:.4f} "
        f"(contact at 2D = {2 * D:g}: {'YES' if m['physical_contact'] else 'no'})",
        f"farthest from the reference: {far[0]} {far[1]:.4f} (R_bar = {R_bar:g}: "
        f"{'inside' if m['within_range'] else 'OUTSIDE'})",
        f"final formation error |z_e|: {fe}",
        'l-l targets at T_r: ' + ('no phase ended' if ll is None else f'max error {ll:.2e}'),
    ]
    return '\n'.join(lines)
