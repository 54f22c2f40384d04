// usm_filter: glitch filter / debounce for one synchronised line.
// The output takes a new level only after the input has held it for CLKS
// consecutive clocks: a pulse of CLKS clocks or more passes (delayed by
// CLKS clocks), a shorter one is ignored. CLKS = 1 is a plain register.
`default_nettype none
module usm_filter #(
    parameter CLKS = 1
) (
    input  wire clk,
    input  wire rst,
    input  wire in,
    output reg  out
);
    localparam W = (CLKS > 1) ? $clog2(CLKS) : 1;
    localparam integer LAST_I = CLKS - 1;
    localparam [W-1:0] LAST = LAST_I[W-1:0];

    reg [W-1:0] cnt;

    always @(posedge clk) begin
        if (rst) begin
            out <= 1'b0;
            cnt <= {W{1'b0}};
        end else if (in == out) begin
            cnt <= {W{1'b0}};
        end else if (cnt == LAST) begin
            out <= in;
            cnt <= {W{1'b0}};
        end else begin
            cnt <= cnt + 1'b1;
        end
    end
endmodule
`default_nettype wire
