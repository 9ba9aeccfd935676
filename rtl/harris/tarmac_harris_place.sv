// SPDX-License-Identifier: Apache-2.0
// Where a centre falls in the tiling: the bookkeeping the sort unit needs, from the position
// (x, y) of a window stream whose centre lags it by OFS pixels and rows.
// Tiles cover the centres 0 ... W-1-OFS (those the stream visits); a tile row segment ends at
// the tile's last column or at the stream's last column, a tile at its last row or the
// stream's last row.
module tarmac_harris_place #(
  parameter int XW        = 11,
  parameter int YW        = 10,
  parameter int TILE_LOG2 = 7,
  parameter int OFS       = 2   // centre = (x - OFS, y - OFS)
) (
  input  logic [XW-1:0] x,
  input  logic [YW-1:0] y,
  input  logic [XW-1:0] w,      // frame size
  input  logic [YW-1:0] h,
  input  logic          last,   // x == w - 1
  output logic          c_ok,   // a centre of the frame
  output logic [XW-1:0] cx,
  output logic [YW-1:0] cy,
  output logic          seg_start,
  output logic          seg_end,
  output logic          row0,
  output logic          row_end,
  output logic [XW-1:0] ntx,    // tiles of the frame
  output logic [YW-1:0] nty
);

  localparam int T = 1 << TILE_LOG2;

  assign c_ok      = (x >= XW'(OFS)) && (y >= YW'(OFS));
  assign cx        = x - XW'(OFS);
  assign cy        = y - YW'(OFS);
  assign seg_start = (cx[TILE_LOG2-1:0] == '0);
  assign seg_end   = (cx[TILE_LOG2-1:0] == '1) || last;
  assign row0      = (cy[TILE_LOG2-1:0] == '0);
  assign row_end   = (cy[TILE_LOG2-1:0] == '1) || (y == h - 1'b1);
  assign ntx = (w > XW'(OFS)) ? XW'((w - XW'(OFS) + XW'(T - 1)) >> TILE_LOG2) : '0;
  assign nty = (h > YW'(OFS)) ? YW'((h - YW'(OFS) + YW'(T - 1)) >> TILE_LOG2) : '0;

endmodule
