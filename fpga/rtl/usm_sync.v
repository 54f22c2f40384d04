// usm_sync: two-flop synchroniser for asynchronous inputs (encoder lines,
// switches, fault pins). Output is 2 clocks behind the pin (plus up to one
// clock of metastability/phase uncertainty for a truly asynchronous input).
`default_nettype none
module usm_sync #(
    parameter WIDTH = 1
) (
    input  wire             clk,
    input  wire             rst,
    input  wire [WIDTH-1:0] d,
    output wire [WIDTH-1:0] q
);
    (* ASYNC_REG = "TRUE" *) reg [WIDTH-1:0] s1;
    (* ASYNC_REG = "TRUE" *) reg [WIDTH-1:0] s2;

    always @(posedge clk) begin
        if (rst) begin
            s1 <= {WIDTH{1'b0}};
            s2 <= {WIDTH{1'b0}};
        end else begin
            s1 <= d;
            s2 <= s1;
        end
    end

    assign q = s2;
endmodule
`default_nettype wire
