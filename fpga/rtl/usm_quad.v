// usm_quad: x4 quadrature decoder with glitch filter and index latch.
//
// Inputs a, b, z are already synchronised (usm_sync). Each goes through a
// FILTER_CLKS glitch filter. Counting: every legal edge of the filtered
// lines moves COUNT by one; up when A leads B (A rises while B is low),
// i.e. the sequence (a,b) 00 -> 10 -> 11 -> 01 -> 00 counts up. COUNT is
// 32 bits and wraps modulo 2^32 both ways.
//
// An illegal transition (both filtered lines change in the same clock, a
// skipped state) does not move COUNT and raises `illegal` for one clock;
// the core latches it as ENCODER_FAULT.
//
// Index: at a rising edge of the filtered z line INDEX_COUNT takes COUNT as
// it is after that clock's step (a quadrature edge decoded in the same
// clock is included), and one clock later INDEX_EVENTS increments (wraps at
// 2^32): the register map's "INDEX_COUNT before INDEX_EVENTS".
//
// Pipeline: the decoded step (up/down) and the index edge are registered
// before the 32-bit adder, so COUNT moves 2 clocks after the filtered line
// changes; `illegal` is not delayed (it is the fault path).
`default_nettype none
module usm_quad #(
    parameter FILTER_CLKS = 8
) (
    input  wire        clk,
    input  wire        rst,
    input  wire        a,
    input  wire        b,
    input  wire        z,
    output reg  [31:0] count,
    output reg  [31:0] index_count,
    output reg  [31:0] index_events,
    output wire        illegal
);
    wire af, bf, zf;

    usm_filter #(.CLKS(FILTER_CLKS)) u_fa (.clk(clk), .rst(rst), .in(a), .out(af));
    usm_filter #(.CLKS(FILTER_CLKS)) u_fb (.clk(clk), .rst(rst), .in(b), .out(bf));
    usm_filter #(.CLKS(FILTER_CLKS)) u_fz (.clk(clk), .rst(rst), .in(z), .out(zf));

    reg ad, bd, zd;
    reg step_q, up_q, index_q;
    reg index_pending;

    wire da = af ^ ad;
    wire db = bf ^ bd;
    wire step = da ^ db;
    // A changed alone: up when the new levels differ; B alone: up when equal.
    wire up = da ? (af ^ bf) : ~(af ^ bf);
    wire [31:0] count_next = count + (!step_q ? 32'd0 : (up_q ? 32'd1 : 32'hFFFF_FFFF));
    wire index_edge = zf & ~zd;

    assign illegal = da & db;

    always @(posedge clk) begin
        if (rst) begin
            ad <= 1'b0;
            bd <= 1'b0;
            zd <= 1'b0;
            step_q <= 1'b0;
            up_q <= 1'b0;
            index_q <= 1'b0;
            count <= 32'd0;
            index_count <= 32'd0;
            index_events <= 32'd0;
            index_pending <= 1'b0;
        end else begin
            ad <= af;
            bd <= bf;
            zd <= zf;
            step_q <= step;
            up_q <= up;
            index_q <= index_edge;
            count <= count_next;
            if (index_q)
                index_count <= count_next;
            index_pending <= index_q;
            if (index_pending)
                index_events <= index_events + 32'd1;
        end
    end
endmodule
`default_nettype wire
