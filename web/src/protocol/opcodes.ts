/** First byte of every binary WebSocket frame (PROTOCOL.md, "Binary frames"). */
export const OP_TILE = 0x01;
export const OP_TRAJECTORY = 0x02;
export const OP_STATUS = 0x03;

export const PROTOCOL_VERSION = 1;
