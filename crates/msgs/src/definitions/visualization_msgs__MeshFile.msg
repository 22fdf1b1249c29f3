# A mesh carried in the message.
string filename
uint8[] data
