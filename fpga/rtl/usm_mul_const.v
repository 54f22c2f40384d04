// usm_mul_const: serial (shift-add) multiplier by a constant, with rounding:
//   y = round(a * K / 2^SHIFT)   (ties up), the low RW bits of it.
// `start` (while not busy) takes `a`; AW + 1 clocks later `done` pulses for
// one clock with `y` valid (y holds until the next result).
`default_nettype none
module usm_mul_const #(
    parameter AW = 8,             // operand width (>= 2)
    parameter KW = 8,             // constant width
    parameter [KW-1:0] K = 1,
    parameter SHIFT = 1,          // 1 <= SHIFT <= AW + KW
    parameter RW = 32             // result width (zero-extended if wider than the product)
) (
    input  wire          clk,
    input  wire          rst,
    input  wire          start,
    input  wire [AW-1:0] a,
    output reg           busy,
    output reg           done,
    output reg  [RW-1:0] y
);
    localparam PW = AW + KW;
    localparam CW = $clog2(AW + 1);
    localparam integer AW_I = AW;
    localparam [CW-1:0] STEPS = AW_I[CW-1:0];
    localparam RB = PW - SHIFT + 2;   // p[PW-1:SHIFT-1] and a carry

    reg [PW-1:0] p;
    reg [CW-1:0] n;

    wire [KW:0] upper = {1'b0, p[PW-1:AW]} + (p[0] ? {1'b0, K} : {(KW + 1){1'b0}});
    // round(p / 2^SHIFT) = ((p >> (SHIFT-1)) + 1) >> 1
    wire [RB-1:0] r = {1'b0, p[PW-1:SHIFT-1]} + {{(RB - 1){1'b0}}, 1'b1};
    /* verilator lint_off UNUSEDSIGNAL */
    wire [RB+RW-1:0] r_ext = {{RW{1'b0}}, r};
    /* verilator lint_on UNUSEDSIGNAL */

    always @(posedge clk) begin
        if (rst) begin
            busy <= 1'b0;
            done <= 1'b0;
            p <= {PW{1'b0}};
            n <= {CW{1'b0}};
            y <= {RW{1'b0}};
        end else begin
            done <= 1'b0;
            if (start && !busy) begin
                p <= {{KW{1'b0}}, a};
                n <= STEPS;
                busy <= 1'b1;
            end else if (busy) begin
                if (n != {CW{1'b0}}) begin
                    p <= {upper, p[AW-1:1]};
                    n <= n - 1'b1;
                end else begin
                    y <= r_ext[RW:1];
                    busy <= 1'b0;
                    done <= 1'b1;
                end
            end
        end
    end
endmodule
`default_nettype wire
