#version 450
// Does nothing: nvs-bench times dispatch and submission overhead with it.
layout(local_size_x = 64) in;
void main() {}
