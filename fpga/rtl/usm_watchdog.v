// usm_watchdog: while `enable` is set, `expired` rises when more than
// timeout_us microseconds (timeout_us * CLK_HZ/1e6 clocks) have passed
// since the last `restart` (a WATCHDOG_KICK write of a new value) or since
// `enable` was set. While `enable` is clear the timer is held at zero, so
// arming starts a fresh period. The time base is a prescaler of CLK_HZ/1e6
// clocks per microsecond, reset with the timer: the trip is exact to the
// clock (expired is first high timeout_us*CLK_PER_US + 2 clocks after the
// edge that registers the restart: the elapsed time is compared, then the
// result registered). The microsecond count saturates, so any 32-bit timeout
// works (up to ~71.6 minutes).
`default_nettype none
module usm_watchdog #(
    parameter CLK_HZ = 100000000
) (
    input  wire        clk,
    input  wire        rst,
    input  wire        enable,
    input  wire        restart,
    input  wire [31:0] timeout_us,
    output wire        expired
);
    localparam CLK_PER_US = CLK_HZ / 1000000;
    localparam PW = (CLK_PER_US > 1) ? $clog2(CLK_PER_US) : 1;
    localparam integer PRE_LAST_I = CLK_PER_US - 1;
    localparam [PW-1:0] PRE_LAST = PRE_LAST_I[PW-1:0];

    reg [PW-1:0] pre;
    reg [31:0] us;

    always @(posedge clk) begin
        if (rst || !enable || restart) begin
            pre <= {PW{1'b0}};
            us <= 32'd0;
        end else if (pre == PRE_LAST) begin
            pre <= {PW{1'b0}};
            if (us != 32'hFFFF_FFFF)
                us <= us + 32'd1;
        end else begin
            pre <= pre + 1'b1;
        end
    end

    // elapsed = us * CLK_PER_US + pre > timeout_us * CLK_PER_US, registered
    // (the compare is a 32-bit carry chain; `run` fans out widely), and
    // ANDed with the present `enable`: disarming takes effect at once (a
    // CONTROL write of FAULT_CLEAR with WATCHDOG_ENABLE clear must clear the
    // trip, not see a stale expiry latch it again).
    reg late;

    always @(posedge clk) begin
        if (rst)
            late <= 1'b0;
        else
            late <= enable && !restart
                && ((us > timeout_us) || ((us == timeout_us) && (pre != {PW{1'b0}})));
    end

    assign expired = late && enable;
endmodule
`default_nettype wire
