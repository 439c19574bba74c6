"""Device helpers of the stencil bond layout (warp_pd/stencil.py builds its tables): a point's
lattice cell, the row of its class, and a reference position from the per-axis tables."""

import functools

import warp as wp


@wp.func
def lattice_cell(i: wp.int32, dims: wp.vec3i):
    """(a, b, c) of point i = a + n0 (b + n1 c)."""
    t = i / dims[0]
    return wp.vec3i(i - t * dims[0], t - (t / dims[1]) * dims[1], t / dims[1])


@wp.func
def cell_class(cell: wp.vec3i, dims: wp.vec3i, class_step: wp.array(dtype=wp.int32)):
    """The class of a cell: how far it is from each face, clipped at the stencil's reach."""
    return class_step[cell[0]] + class_step[dims[0] + cell[1]] + class_step[dims[0] + dims[1] + cell[2]]


@functools.cache
def position_func(vec3):
    """x0 of the point in `cell` from the per-axis tables: three entries, two of them zero in each
    component, so the sum is exactly x0 as stored."""

    @wp.func
    def cell_position(cell: wp.vec3i, dims: wp.vec3i, coords: wp.array(dtype=vec3)):
        return coords[cell[0]] + coords[dims[0] + cell[1]] + coords[dims[0] + dims[1] + cell[2]]

    return cell_position


@wp.struct
class PartnerTables:
    """Where a one-off pass over the bonds finds slot k's partner: the stored partners
    (explicit layout; a placeholder with the stencil) or the stencil's tables (placeholders in
    the explicit layout)."""

    partner: wp.array2d(dtype=wp.int32)
    dims: wp.vec3i
    size: wp.int32
    offsets: wp.array(dtype=wp.vec4i)
    class_rows: wp.array(dtype=wp.int16)
    class_step: wp.array(dtype=wp.int32)


@functools.cache
def partner_funcs(stencil: bool):
    """(class_row, partner_of) over PartnerTables in either layout: with the stencil, slot k's
    partner from the tables (nothing stored); else the stored partner. The row is a point's
    class row, found once per point (0 in the explicit layout)."""

    @wp.func
    def class_row(i: wp.int32, t: PartnerTables):
        row = int(0)
        if wp.static(stencil):
            row = cell_class(lattice_cell(i, t.dims), t.dims, t.class_step) * t.size
        return row

    @wp.func
    def partner_of(i: wp.int32, k: wp.int32, row: wp.int32, t: PartnerTables):
        if wp.static(stencil):
            return i + t.offsets[wp.int32(t.class_rows[row + k])][3]
        return t.partner[k, i]

    return class_row, partner_of


def partner_tables(model) -> PartnerTables:
    """The model's PartnerTables, as a launch argument."""
    t = PartnerTables()
    t.partner = model.partner_input
    t.dims, t.size, t.offsets, t.class_rows, t.class_step = model.layout_inputs[:5]
    return t


@wp.func
def cell_shift(cell: wp.vec3i, offset: wp.vec4i):
    """The cell at index-axis offset (offset[0], offset[1], offset[2]) from `cell`."""
    return wp.vec3i(cell[0] + offset[0], cell[1] + offset[1], cell[2] + offset[2])


@wp.func
def stencil_reverse(k: wp.int32, i: wp.int32, cell_j: wp.vec3i, number: wp.int32, reverse: wp.array2d(dtype=wp.int32),
                    dims: wp.vec3i, class_step: wp.array(dtype=wp.int32), size: wp.int32,
                    slot_of: wp.array(dtype=wp.int16), opposite: wp.array(dtype=wp.int32)):
    """The slot number at j of bond (j, i), for bond (i, j) in slot k of i at stencil offset
    `number`: the opposite offset's place in j's class."""
    return wp.int32(slot_of[cell_class(cell_j, dims, class_step) * size + opposite[number]])


@wp.func
def explicit_reverse(k: wp.int32, i: wp.int32, cell_j: wp.vec3i, number: wp.int32, reverse: wp.array2d(dtype=wp.int32),
                     dims: wp.vec3i, class_step: wp.array(dtype=wp.int32), size: wp.int32,
                     slot_of: wp.array(dtype=wp.int16), opposite: wp.array(dtype=wp.int32)):
    """The slot number at j of bond (j, i), stored per slot in the explicit layout."""
    return reverse[k, i]


stencil_class_row, stencil_partner_of = partner_funcs(True)


@wp.kernel(enable_backward=False)
def fill_partners(tables: PartnerTables, bond_count: wp.array(dtype=wp.int32), partner: wp.array2d(dtype=wp.int32)):
    """The explicit layout's partner of every slot, from the stencil (-1 past a point's count)."""
    i = wp.tid()
    row = stencil_class_row(i, tables)
    for k in range(bond_count[i]):
        partner[k, i] = stencil_partner_of(i, k, row, tables)
